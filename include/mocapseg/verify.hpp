// Boundary verification: neighbouring segments that the two feature sets' GMMs cannot tell apart
// are one behaviour, and their boundary is removed. Not in the paper: it generalises the paper's
// "short segments merge into their nearest neighbour" (section 4.1, step 5) from length to content.
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "mocapseg/features.hpp"
#include "mocapseg/gmm.hpp"
#include "mocapseg/regions.hpp"
#include "mocapseg/types.hpp"

namespace mocapseg {

struct VerifyParams {
  /// Symmetric divergence (nats per frame, summed over both feature sets) below which two
  /// neighbouring segments merge; 0 disables the step. A divergence is invariant to the units and
  /// scale of the features, so one value means the same on every take. With the GMMs' covariance
  /// floor below, false cuts measure mostly 80-180 on the spliced takes (24 of the 46 boundaries
  /// found away from a splice) and true changes 277 and up (all but 5 of 526); on the real takes
  /// the false cuts that merge measure 109-111 (14_14's arm circles) and 220-226 (a cut in its
  /// twist), the weakest true changes 412-504 (86_01), each range over the boundary moved by -3 to
  /// +3 frames. 250 lies between with margin both ways. It was 1000 with a floor of 1e-3
  /// (1500 until 2026-12-18), where the same estimate spread 2-3 times wider (README,
  /// docs/accuracy.md).
  double min_divergence = 250;
  /// Covariance floor of the merge's GMMs, relative to each segment's per-dimension variance
  /// (GmmParams::covariance_floor; refinement keeps its own). Three full-covariance components fit
  /// on a few dozen 30 Hz samples of a nearly still or tightly repeated motion collapse onto its
  /// thinnest directions, and the divergence then measures those: with a floor of 1e-3 (until
  /// 2026-12-18) 86_01's weakest change measured 1424-1859 as its boundary moved by 3 frames,
  /// with 0.1 454-489. A floor of 10% of the variance keeps every component at least about a
  /// third of the data's spread wide in each dimension. 0.05 (threshold 400 or 500) and 0.2 (150)
  /// keep and drop the same boundaries on the real takes, and give the spliced ones 0.918-0.920.
  double covariance_floor = 0.1;
  /// The GMMs fit and score every this many frames of each segment (30 Hz at 120 fps, the
  /// recurrence detector's pose rate). Neighbouring frames hold nearly the same pose; fitting on
  /// one rate of samples in time makes the divergence the same at any capture rate (with every
  /// frame, 86_01's true changes fall under 2000 at 60 fps: README), on a quarter of the frames.
  int sample_step = 4;
  /// Keep a boundary only where the recurrence score (recurrence.hpp) reaches this within the
  /// recurrence detector's pending reach: the motion after the boundary must bring poses the
  /// motion before it did not hold. A unit-free test of each boundary on its own, before the GMM
  /// merge; 0 disables it. 1.5 lies midway between 1 (the new motion recurs as well as the old
  /// one does in itself: no change) and the detector's own threshold, 2; on the labelled takes any
  /// value from 1.1 to 1.95 keeps and drops the same boundaries with the default detector (at
  /// 2.0 86_01 loses one; with the paper's, 2.0 also drops one of 14_14's false cuts; README).
  double min_novelty = 1.5;
};

/// The boundaries near which `score` reaches `threshold`: within `reach` frames either side.
[[nodiscard]] std::vector<int> keep_where_score_reaches(const Eigen::VectorXd& score,
                                                        const std::vector<int>& boundaries,
                                                        double threshold, int reach);

/// Estimated symmetric KL divergence between segments `left` and `right`, nats per frame:
/// mean_R[log p_R - log p_L] + mean_L[log p_L - log p_R], with GMMs fitted on each segment, summed
/// over the angle and distance features; every `sample_step`th frame of each segment is used.
/// The steps below fit them with `gmm` and VerifyParams::covariance_floor.
[[nodiscard]] double segment_divergence(const TakeFeatures& features, const Interval& left,
                                        const Interval& right, const GmmParams& gmm,
                                        int sample_step);

/// Keeps each refined boundary (refined[k], of regions.pending[k]) whose sides within the
/// frames refinement modelled around it (refinement_neighbourhood) diverge at least
/// min_divergence. The streaming segmenter verifies a boundary so when it refines it, on the
/// frames it holds then; offline runs the same test before the whole-segment merge, so that both
/// decide a boundary on the same frames. Throws std::invalid_argument unless refined has one
/// boundary per pending region.
[[nodiscard]] std::vector<int> keep_distinct_neighbourhoods(const TakeFeatures& features,
                                                            const Regions& regions,
                                                            const std::vector<int>& refined,
                                                            int context,
                                                            const VerifyParams& params,
                                                            const GmmParams& gmm);

/// Removes, weakest first, every boundary whose neighbouring segments diverge less than
/// min_divergence (re-measuring the merged segment's new neighbours each time).
[[nodiscard]] std::vector<int> merge_similar_segments(const TakeFeatures& features,
                                                      std::vector<int> boundaries,
                                                      const VerifyParams& params,
                                                      const GmmParams& gmm);

}  // namespace mocapseg
