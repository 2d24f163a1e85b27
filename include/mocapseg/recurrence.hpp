// A scale-free change detector that tolerates the variety inside a behaviour: does the motion
// after frame t recur in the motion before it?
//
// Two windows meet at t: A, the `before` frames before it, and B, the `after` frames from it on.
// Every pose (both feature sets side by side: 12 angles in radians, 12 root distances in metres)
// is compared with its nearest pose in the other window, left-right mirrored poses counting as
// the same (a knee raise on the left leg recurs as one on the right). The score is the mean
// nearest-pose distance across the windows over the mean nearest-pose distance within each window
// (poses closer in time than `exclusion`, or nearer along the motion's path than
// `path_exclusion`, left out, so that a pose is not its own neighbour).
//
// Why this statistic: a periodic or alternating behaviour (jumping jacks, knee raises, walking
// with turns) revisits the same poses, so across and within distances agree and the score stays
// near 1 whatever the behaviour's speed or range; a new behaviour brings poses the past window
// never held. Being a ratio of two distances in the same units, the score is unit-free: a
// threshold of 2 means "the new motion is twice as far from anything just seen as the motion is
// from itself" on every take, unlike a threshold on the paper's [0, 180] scale. (Only which
// poses count as one moment is a length in the poses' units: `path_exclusion`.)
//
// Look-ahead: `after` frames (the score of frame t is known when frame t + after - step arrives,
// the last sample of window B), plus the peak's confirmation. The same RecurrenceDetector serves
// offline (recurrence_score pushes the whole take) and streaming.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <optional>
#include <vector>

#include "mocapseg/features.hpp"
#include "mocapseg/score_peaks.hpp"

namespace mocapseg {

struct RecurrenceParams {
  /// Frames of window A (2.5 s): at least two cycles of the slow periodic behaviours (a knee
  /// raise on each leg, an arm circle: 1-1.2 s each), so a behaviour's poses are all in it.
  int before = 300;
  /// Frames of window B (1.5 s), the look-ahead: at least one cycle of the new behaviour.
  int after = 180;
  /// Poses are sampled every `step` frames (30 Hz at 120 fps): neighbouring frames add no poses
  /// a 24-D nearest-neighbour search could tell apart, and cost 16 times more.
  int step = 4;
  /// Within a window, poses closer in time than this many frames (0.2 s) are not neighbours.
  int exclusion = 24;
  /// Nor are poses the motion between which covers less than this path length (the sum of the
  /// pose distances from sample to sample, in the poses' units: radians and metres). A pose
  /// 0.2 s away is still the same moment where the motion is slow (a hold, a turning point, a
  /// slower performer), and there the time alone made a pose its own neighbour: the within
  /// distance shrank and the score rose with no change of behaviour. 0.25 is about the slowest
  /// tenth of the motion per 0.2 s on the labelled takes (0.25-0.30), so at CMU's tempo it
  /// reaches past 0.2 s only in the slowest moments. It leaves the labelled takes' boundaries
  /// as they are and cuts takes slowed 1.25 and 1.5 times less often (README, "slower and
  /// faster actors"); 0 = time alone.
  double path_exclusion = 0.25;
  /// Compare each pose with the other's left-right mirror too (the smaller distance counts).
  bool mirror = true;
  /// Peak threshold on the score (unit-free; 1 = the new motion recurs as well as the old).
  double threshold = 2.0;
  /// Frames either side of a peak that form its pending region, where refinement may move it
  /// (0.5 s: the accuracy users cut clips at). The score's own peak already sits at the change;
  /// a wider region lets the GMM split wander to the far side of a transition.
  int pending = 60;
  /// Frames before a peak that its pending region may reach back, while the score stays above
  /// half the peak (1.5 s less a frame: as far as the peak picker allows, which keeps pending
  /// regions a minimum segment apart); 0 = `pending`. The score peaks once window B holds only
  /// the new behaviour, so a gradual change lies mostly before its peak, and reaching back costs
  /// no look-ahead. On the spliced takes F1@60 rises from 0.897 to 0.911 against 60 frames, and
  /// the boundaries found lie nearer the human cuts on the real ones (README). The default
  /// since 2026-12-18; a boundary placed earlier is refined later after it, which the shorter
  /// confirmation below pays for.
  int pending_before = 179;
  /// Frames after a peak with no higher score before the stream refines it (0.75 s;
  /// ScorePeakPicker's confirmation, 0: min_segment - 1). A higher score within min_segment
  /// still displaces it: the stream then retracts the boundary and announces the higher peak,
  /// so the final segmentation is the offline one whatever this is. With refinement at L
  /// frames of right side it sets most of the refined delay: 0.75 s keeps each labelled take's
  /// median refined delay under the 3 s the streaming issue asks with the pending regions
  /// above (1 s: 86_01's is 3.14 s); each 0.25 s less about doubles the peaks superseded on the
  /// spliced takes (14 / 27 / 54 at 1 / 0.75 / 0.5 s; README).
  int confirmation = 90;
};

/// One pose of both feature sets as the detector compares them.
using PoseRow = Eigen::Matrix<double, 1, 2 * kFeatureDims>;

/// Streaming form: push one frame's features at a time. Fixed capacity (before + after frames of
/// samples), no allocation after construction.
class RecurrenceDetector {
 public:
  explicit RecurrenceDetector(const RecurrenceParams& params);

  using Score = FrameScore;

  /// Consumes frame `frames_pushed()`; on a sample frame (every `step`), returns the score of the
  /// sample whose window B this frame completes: the one `after - step` frames back.
  [[nodiscard]] std::optional<Score> push(const FeatureRow& angles, const FeatureRow& distances);
  /// End of the take: the scores of the samples whose window B the take cut short (down to
  /// half of `after`), in frame order.
  [[nodiscard]] std::vector<Score> finish();

  [[nodiscard]] int frames_pushed() const { return frames_; }
  [[nodiscard]] const RecurrenceParams& params() const { return params_; }

 private:
  [[nodiscard]] int slot(int sample) const { return sample % capacity_; }
  /// Whether two samples of one window are too near, in time or along the path, to be
  /// neighbours (`path_at_a`: sample a's path length, read once per a by the caller).
  [[nodiscard]] bool same_moment(int a, double path_at_a, int b) const;
  void add_sample(const PoseRow& pose);
  [[nodiscard]] std::optional<double> score_at(int sample, int samples_after) const;
  [[nodiscard]] double mean_nearest(int first_a, int count_a, int first_b, int count_b,
                                    bool within) const;

  RecurrenceParams params_;
  int before_samples_, after_samples_, exclusion_samples_, min_samples_;
  int capacity_;
  int frames_ = 0;
  int samples_ = 0;  // samples added so far; sample s is frame s * step
  std::vector<PoseRow> poses_;         // ring of the last capacity_ samples
  std::vector<double> path_;           // ring: path length from the first sample to each
  Eigen::MatrixXd distance_;           // capacity_ x capacity_, by ring slot
  std::array<int, 2 * kFeatureDims> mirror_{};
};

/// Offline: the detector run over the whole take. Score per frame, linearly interpolated between
/// samples; 0 where no score is defined (the take's first and last half-windows).
[[nodiscard]] Eigen::VectorXd recurrence_score(const TakeFeatures& features,
                                               const RecurrenceParams& params);

}  // namespace mocapseg
