// A scale-free change detector on both feature sets: at every frame, the symmetric Kullback-Leibler
// divergence between diagonal Gaussians fitted to the W frames before it and the W frames from it
// on, per dimension. A KL divergence does not change when a feature is rescaled, so its threshold
// (nats per feature dimension) means the same on every take, unlike a threshold on the paper's
// [0, 180] scale, which each take's extremes set. Status: experimental (`--method divergence`);
// README "Accuracy" shows it does not yet beat the paper's detector.
#pragma once

#include <Eigen/Dense>
#include <optional>
#include <vector>

#include "mocapseg/features.hpp"
#include "mocapseg/score_peaks.hpp"
#include "mocapseg/sliding_moments.hpp"

namespace mocapseg {

struct DivergenceParams {
  /// Frames in each of the two windows (1 s): one to two cycles of the periodic behaviours
  /// (jumping jacks, jogging, walking: 0.5-1.2 s per cycle), so a window's mean and spread describe
  /// the behaviour, not the phase. It is also the detector's look-ahead.
  int window = 120;
  /// A candidate needs a peak of at least this many nats per dimension (the mean of the two
  /// feature sets). 1 nat: the two windows' Gaussians are told apart with high confidence.
  double threshold = 1.0;
  /// Each window's variances are shrunk this far towards the pair's pooled variance (both windows
  /// and the spread of their means): a feature that barely moves in one window would otherwise
  /// make any small change look infinitely surprising. Scale-free.
  double shrinkage = 0.2;
};

/// Streaming form: push one frame's features at a time. Look-ahead W - 1 frames: the score of
/// frame t is known when frame t + W - 1 (the last of the window after it) arrives. The two
/// windows' moments slide along (SlidingMoments: O(d^2) per frame, periodically recomputed
/// exactly); nothing is allocated after construction.
class DivergenceDetector {
 public:
  /// Throws std::invalid_argument for a window below 2 frames.
  explicit DivergenceDetector(const DivergenceParams& params);

  /// Consumes the take's next frame; from its frame 2W - 1 on (counting from 0), returns the
  /// score of the frame W - 1 back.
  [[nodiscard]] std::optional<FrameScore> push(const FeatureRow& angles,
                                               const FeatureRow& distances);
  /// End of the take: nothing (a frame's score needs its whole window after it, which the end
  /// cuts short). For the same interface as RecurrenceDetector.
  [[nodiscard]] std::vector<FrameScore> finish() const { return {}; }

 private:
  /// One feature set's window before (the W frames ahead of the window after) and window after.
  struct Windows {
    explicit Windows(std::size_t window) : before(window), after(window) {}
    void push(const FeatureRow& row);
    SlidingMoments<kFeatureDims> before, after;
  };

  DivergenceParams params_;
  Windows angles_, distances_;
  int frames_ = 0;
};

/// Offline: the detector run over the whole take. Score per frame t: divergence between frames
/// [t - W, t) and [t, t + W), nats per dimension, averaged over the angle and distance sets; 0
/// where either window would leave the take.
[[nodiscard]] Eigen::VectorXd divergence_score(const TakeFeatures& features,
                                               const DivergenceParams& params);

}  // namespace mocapseg
