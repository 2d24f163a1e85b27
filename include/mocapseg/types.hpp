// Basic value types shared by every stage: frame intervals, segmentations and their conversions.
#pragma once

#include <vector>

namespace mocapseg {

/// Frames per second of every CMU take (12 Vicon MX-40 cameras at 120 Hz).
inline constexpr double kCmuFps = 120.0;

/// The longest duration one frame-count parameter may name, 2^20 frames (2.4 h at 120 fps), and
/// the highest capture rate a take may have, 10 kHz (above any optical or inertial system's).
/// Together they keep every parameter scaled to a take's rate, and the sums of a few dozen of
/// them that the stream's history needs, within an int.
inline constexpr int kMaxDurationFrames = 1 << 20;
inline constexpr double kMaxFrameRate = 10000.0;

/// Throws std::invalid_argument unless `fps` is a frame rate: positive and finite.
void check_frame_rate(double fps);

/// Throws std::invalid_argument when a frame-count parameter names more than
/// kMaxDurationFrames (or is not a number): at_frame_rate checks each before scaling it.
void require_duration(double frames);

/// `frame` (a frame number or a count of frames) at `from_fps` as the frame at the same time at
/// `to_fps`, rounded to the nearest. Throws as check_frame_rate, and std::invalid_argument when
/// the result does not fit an int (one rate absurdly above the other).
[[nodiscard]] int rescale_frame(int frame, double from_fps, double to_fps);

/// Every frame-count parameter is documented, defaulted and set in frames at kCmuFps, so that
/// it names one duration at any capture rate. `frames_at_120` at a source of `fps` frames per
/// second: rounded to the nearest frame, and at least 1 when it was positive (0 stays 0).
/// Throws as rescale_frame.
[[nodiscard]] int frames_at_rate(int frames_at_120, double fps);

/// A closed interval of 0-based frame indices, [start, end] inclusive.
struct Interval {
  int start = 0;
  int end = -1;
  [[nodiscard]] int length() const { return end - start + 1; }
  [[nodiscard]] bool empty() const { return end < start; }
  [[nodiscard]] bool contains(int frame) const { return frame >= start && frame <= end; }
  friend bool operator==(const Interval&, const Interval&) = default;
};

/// A segmentation of frames [0, frames): segments cover every frame once, in order.
/// A boundary is the first frame of every segment but the first.
[[nodiscard]] std::vector<Interval> segments_from_boundaries(const std::vector<int>& boundaries,
                                                            int frames);
[[nodiscard]] std::vector<int> boundaries_from_segments(const std::vector<Interval>& segments);

}  // namespace mocapseg
