// Score curves of the scale-free detectors (recurrence, divergence) and their peaks as
// candidates. One curve builder and one streaming picker serve offline (score_peaks runs the
// picker over the whole curve) and the streaming segmenter, so both find the same peaks.
//
// A frame is a peak when its score reaches the threshold and is the highest within
// `min_separation` frames either side (of equal values the earlier wins): non-maximum suppression
// with a fixed radius, which needs only a bounded look-ahead. Its candidate window spans the
// frames around it where the score stays at or above half the peak: the pending region that
// refinement may move the boundary in. It reaches at most `max_half_width` frames either side
// (and less than `min_separation`), or back as far as `max_reach_before` when that is given (a
// two-window score peaks once the window after holds only the new behaviour, at the end of a
// gradual transition; looking back costs no look-ahead).
//
// Online, a peak is reported as soon as it is a candidate: the first value above the threshold
// that is higher than the `min_separation - 1` values before it. It moves while a higher value
// comes within `min_separation` frames, and becomes final `max(min_separation - 1,
// max_half_width)` frames after its frame, when nothing can displace it and its window is known.
// Before that it is confirmed, `confirmation` frames after its frame (at least its window's
// half-width): a peak that rises no higher for that long is rarely displaced later, so a stream
// may act on it then; if a higher value does come before it is final, that value is a new peak
// that supersedes the confirmed one. Which peaks become final does not depend on `confirmation`.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <optional>
#include <vector>

#include "mocapseg/coarse.hpp"
#include "mocapseg/features.hpp"
#include "mocapseg/ring_buffer.hpp"

namespace mocapseg {

/// A detector's score of one frame, once known.
struct FrameScore {
  int frame = 0;
  double value = 0;
};

/// Turns a detector's scores into a per-frame curve as they arrive: linear between consecutive
/// samples `step` frames apart, 0 before the first, after the last and across a sample without
/// a score. Offline and streaming build the curve with it, frame by frame, so both see the same
/// values.
class ScoreCurveBuilder {
 public:
  explicit ScoreCurveBuilder(int step) : step_(step) {}

  /// Appends, through `append(double)`, every frame up to and including `score.frame`.
  template <class Append>
  void add(const FrameScore& score, Append&& append) {
    const bool joined = last_frame_ >= 0 && score.frame - last_frame_ == step_;
    for (int frame = last_frame_ + 1; frame < score.frame; ++frame)
      append(joined ? last_value_ + (score.value - last_value_) * (frame - last_frame_) / step_
                    : 0.0);
    append(score.value);
    last_frame_ = score.frame;
    last_value_ = score.value;
  }
  /// Appends zeros up to frame `frames - 1`.
  template <class Append>
  void finish(int frames, Append&& append) {
    for (int frame = last_frame_ + 1; frame < frames; ++frame) append(0.0);
    last_frame_ = std::max(last_frame_, frames - 1);
  }

 private:
  int step_;
  int last_frame_ = -1;
  double last_value_ = 0;
};

/// Offline: a streaming detector (push(angles, distances) -> optional FrameScore, finish() ->
/// the scores the take's end cut short) run over the whole take, its scores made a per-frame
/// curve by a ScoreCurveBuilder of `step`.
template <class Detector>
[[nodiscard]] Eigen::VectorXd detector_curve(Detector& detector, const TakeFeatures& features,
                                             int step) {
  ScoreCurveBuilder builder(step);
  Eigen::VectorXd curve(features.frames());
  int filled = 0;
  const auto append = [&](double value) { curve[filled++] = value; };
  for (int t = 0; t < features.frames(); ++t)
    if (const auto score = detector.push(features.angles.row(t), features.distances.row(t)))
      builder.add(*score, append);
  for (const FrameScore& score : detector.finish()) builder.add(score, append);
  builder.finish(features.frames(), append);
  return curve;
}

class ScorePeakPicker {
 public:
  /// What a pushed value did to the current peak.
  struct Update {
    Candidate candidate;  ///< the peak as known now (its window clipped to the values seen)
    bool fresh = false;   ///< a new peak (else the current one moved or became confirmed or final)
    /// Fresh, and the peak reported before was confirmed: that one is void.
    bool supersedes = false;
    bool confirmed = false;  ///< its window is known and it has stood for `confirmation` frames
    bool final = false;      ///< it will not change again
  };

  /// A min_separation below 2 counts as 2: a peak needs a frame after it to show it is one.
  /// A confirmation beyond the final delay (or 0) counts as that delay, one below the window's
  /// half-width as the half-width. A max_reach_before below 0 is max_half_width, one beyond
  /// min_separation - 1 is that. Throws std::invalid_argument for max_half_width < 0.
  ScorePeakPicker(double threshold, int min_separation, int max_half_width,
                  int confirmation = 0, int max_reach_before = -1);

  /// The score of frame `frames()`; fixed capacity, no allocation.
  [[nodiscard]] std::optional<Update> push(double value);
  /// End of the curve: the current peak, final, if one is open. (The curve's last frame is
  /// never a peak: nothing after it shows that it is one.)
  [[nodiscard]] std::optional<Update> finish();

  [[nodiscard]] int frames() const { return frames_; }
  /// Frames after a peak's frame at which it becomes final.
  [[nodiscard]] int delay() const { return delay_; }
  /// Frames after a peak's frame at which it is confirmed.
  [[nodiscard]] int confirmation() const { return confirmation_; }
  /// Frames before its peak that a pending region reaches back at most. A peak is found at the
  /// frame being pushed, so no peak to come has a window starting before frames() - this.
  [[nodiscard]] int reach_before() const { return reach_before_; }
  /// Frames after its peak that a pending region reaches at most.
  [[nodiscard]] int reach_after() const { return max_half_width_; }

 private:
  [[nodiscard]] double at(int frame) const { return values_.at_absolute(static_cast<std::size_t>(frame)); }
  [[nodiscard]] bool beats_the_values_before(int frame) const;
  [[nodiscard]] Candidate candidate(int peak, int last_known) const;

  double threshold_;
  int min_separation_, max_half_width_, reach_before_, delay_, confirmation_;
  RingBuffer<double> values_;
  int frames_ = 0;
  int peak_ = -1;  // the open peak's frame; -1 when none is open
  bool confirmed_ = false;  // the open peak has been reported confirmed
};

/// Offline: a fresh picker run over the whole curve; the candidates in frame order.
[[nodiscard]] std::vector<Candidate> score_peaks(const Eigen::VectorXd& score,
                                                 ScorePeakPicker picker);

}  // namespace mocapseg
