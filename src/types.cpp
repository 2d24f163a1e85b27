#include "mocapseg/types.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace mocapseg {

void check_frame_rate(double fps) {
  if (!(fps > 0) || !std::isfinite(fps))
    throw std::invalid_argument("frame rate must be positive, got " + std::to_string(fps));
}

void require_duration(double frames) {
  if (frames <= kMaxDurationFrames) return;  // false for NaN too
  std::ostringstream message;
  message << "a duration of " << frames << " frames is more than the " << kMaxDurationFrames
          << " (" << std::fixed << std::setprecision(1) << kMaxDurationFrames / kCmuFps / 3600
          << " h at 120 fps) a parameter may name";
  throw std::invalid_argument(message.str());
}

int rescale_frame(int frame, double from_fps, double to_fps) {
  check_frame_rate(from_fps);
  check_frame_rate(to_fps);
  // In double: a rate many times the other (a BVH Frame Time of 1e-9 s) overflows an int.
  const double rescaled = std::round(frame * to_fps / from_fps);
  if (std::abs(rescaled) > std::numeric_limits<int>::max()) {
    std::ostringstream message;
    message << "frame " << frame << " at " << from_fps << " fps is frame " << rescaled << " at "
            << to_fps << " fps, more than a frame number holds: is the frame rate right?";
    throw std::invalid_argument(message.str());
  }
  return static_cast<int>(rescaled);
}

int frames_at_rate(int frames_at_120, double fps) {
  check_frame_rate(fps);
  if (frames_at_120 <= 0) return frames_at_120;
  return std::max(1, rescale_frame(frames_at_120, kCmuFps, fps));
}

std::vector<Interval> segments_from_boundaries(const std::vector<int>& boundaries, int frames) {
  std::vector<int> cuts = boundaries;
  std::sort(cuts.begin(), cuts.end());
  cuts.erase(std::unique(cuts.begin(), cuts.end()), cuts.end());
  std::vector<Interval> segments;
  int start = 0;
  for (int cut : cuts) {
    if (cut <= start || cut >= frames) continue;  // out of range or empty segment: not a cut
    segments.push_back({start, cut - 1});
    start = cut;
  }
  if (frames > 0) segments.push_back({start, frames - 1});
  return segments;
}

std::vector<int> boundaries_from_segments(const std::vector<Interval>& segments) {
  std::vector<int> boundaries;
  for (std::size_t i = 1; i < segments.size(); ++i) boundaries.push_back(segments[i].start);
  return boundaries;
}

}  // namespace mocapseg
