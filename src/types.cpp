#include "mocapseg/types.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace mocapseg {

void check_frame_rate(double fps) {
  if (!(fps > 0) || !std::isfinite(fps))
    throw std::invalid_argument("frame rate must be positive, got " + std::to_string(fps));
}

int frames_at_rate(int frames_at_120, double fps) {
  check_frame_rate(fps);
  if (frames_at_120 <= 0) return frames_at_120;
  return std::max(1, static_cast<int>(std::lround(frames_at_120 * fps / kCmuFps)));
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
