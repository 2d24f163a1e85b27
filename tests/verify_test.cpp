// Boundary verification: the unit-free score test, and the GMM divergence of two segments.
#include "mocapseg/verify.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "synthetic_features.hpp"

namespace mocapseg {
namespace {

TEST(KeepWhereScoreReaches, KeepsBoundariesWithAHighEnoughScoreWithinReach) {
  Eigen::VectorXd score = Eigen::VectorXd::Constant(1000, 1.0);
  score[300] = 2.5;  // a peak 20 frames after boundary 280
  score[700] = 1.4;  // below the level
  const std::vector<int> kept = keep_where_score_reaches(score, {280, 500, 700}, 1.5, 30);
  EXPECT_EQ(kept, std::vector<int>({280}));
}

TEST(KeepWhereScoreReaches, ReachIsInclusiveAndClampedToTheTake) {
  Eigen::VectorXd score = Eigen::VectorXd::Zero(100);
  score[40] = 2.0;
  EXPECT_EQ(keep_where_score_reaches(score, {10, 70}, 2.0, 30), std::vector<int>({10, 70}));
  EXPECT_TRUE(keep_where_score_reaches(score, {9, 71}, 2.0, 30).empty());
  EXPECT_EQ(keep_where_score_reaches(score, {99}, 0.0, 500), std::vector<int>({99}));
}

/// Frames of `f` taken every `step`th, from the first: the same motion captured at 1/step the rate.
TakeFeatures every_nth_frame(const TakeFeatures& f, int step) {
  TakeFeatures out;
  const int count = (f.frames() + step - 1) / step;
  out.angles.resize(count, kFeatureDims);
  out.distances.resize(count, kFeatureDims);
  for (int i = 0; i < count; ++i) {
    out.angles.row(i) = f.angles.row(i * step);
    out.distances.row(i) = f.distances.row(i * step);
  }
  return out;
}

TEST(SegmentDivergence, SamplesEveryStepthFrameSoThatARateChangeKeepsItsValue) {
  // Behaviour A for 1600 frames, then B: a mean shift in three of the twelve dimensions.
  const auto mean = [](int t, int d) { return (t >= 1600 && d < 3) ? 5.0 : 0.0; };
  const TakeFeatures f = synthetic(2400, mean, [](int, int) { return 1.0; });
  const GmmParams gmm;
  const Interval a1{0, 799}, a2{800, 1599}, b{1600, 2399};
  const double sampled = segment_divergence(f, a2, b, gmm, 4);
  const TakeFeatures quarter_rate = every_nth_frame(f, 4);
  EXPECT_NEAR(sampled, segment_divergence(quarter_rate, {200, 399}, {400, 599}, gmm, 1),
              1e-9 * std::abs(sampled));
  // Sampled or not, a change diverges more than two stretches of one behaviour.
  for (const int step : {1, 4}) {
    const double across = segment_divergence(f, a2, b, gmm, step);
    const double within = segment_divergence(f, a1, a2, gmm, step);
    EXPECT_GT(across, 2 * within) << "step " << step;
  }
  EXPECT_THROW((void)segment_divergence(f, a2, b, gmm, 0), std::invalid_argument);
}

TEST(KeepDistinctNeighbourhoods, DecidesEachBoundaryOnTheFramesRefinementModelled) {
  // Behaviour A, then B from frame 1500 (a mean shift in three dimensions); one boundary refined
  // inside A, one at the change.
  const auto mean = [](int t, int d) { return (t >= 1500 && d < 3) ? 10.0 : 0.0; };
  const TakeFeatures f = synthetic(3000, mean, [](int, int) { return 1.0; });
  Regions regions;
  regions.confidence = {{0, 699}, {801, 1449}, {1551, 2999}};
  regions.pending = {{{700, 800}, 750, true, true}, {{1450, 1550}, 1500, true, true}};
  const GmmParams gmm;
  VerifyParams params;
  params.min_divergence = 100;
  const int context = 240;
  // The frames modelled: the 240 of each confidence region nearest the pending region, with the
  // merge's covariance floor.
  GmmParams merge = gmm;
  merge.covariance_floor = params.covariance_floor;
  const double inside_a = segment_divergence(f, {460, 749}, {750, 1040}, merge, params.sample_step);
  const double at_change = segment_divergence(f, {1210, 1499}, {1500, 1790}, merge, params.sample_step);
  ASSERT_LT(inside_a, params.min_divergence);
  ASSERT_GT(at_change, params.min_divergence);
  EXPECT_EQ(keep_distinct_neighbourhoods(f, regions, {750, 1500}, context, params, gmm),
            std::vector<int>({1500}));
  // Whole segments would keep the first: alone, its right segment holds all of B.
  EXPECT_EQ(merge_similar_segments(f, {750}, params, gmm), std::vector<int>({750}));
  params.min_divergence = 0;  // disabled: every boundary stays
  EXPECT_EQ(keep_distinct_neighbourhoods(f, regions, {750, 1500}, context, params, gmm),
            std::vector<int>({750, 1500}));
  EXPECT_THROW((void)keep_distinct_neighbourhoods(f, regions, {750}, context, params, gmm),
               std::invalid_argument);
}

// Three tight poses visited in turn (a cyclic behaviour), then the same three moved by a tenth
// of their spacing: far apart for GMMs whose components may be as thin as the poses, one
// behaviour for GMMs no thinner than the merge's floor allows. The merge fits with its own floor,
// whatever refinement's is.
TEST(MergeSimilarSegments, FitsItsGmmsWithItsOwnCovarianceFloor) {
  const auto mean = [](int t, int d) {
    if (d >= 3) return 0.0;
    return 3.0 * ((t / 40) % 3) + (t >= 1200 ? 0.3 : 0.0);
  };
  const TakeFeatures f = synthetic(2400, mean, [](int, int) { return 0.02; });
  GmmParams gmm;
  VerifyParams params;
  GmmParams thin = gmm, floored = gmm;
  thin.covariance_floor = 1e-3;
  floored.covariance_floor = params.covariance_floor;
  const Interval a{0, 1199}, b{1200, 2399};
  const double apart = segment_divergence(f, a, b, thin, params.sample_step);
  const double together = segment_divergence(f, a, b, floored, params.sample_step);
  ASSERT_GT(apart, 10 * together);
  params.min_divergence = std::sqrt(apart * together);
  for (const double refinement_floor : {1e-3, 0.5}) {
    gmm.covariance_floor = refinement_floor;
    params.covariance_floor = 0.1;
    EXPECT_TRUE(merge_similar_segments(f, {1200}, params, gmm).empty()) << refinement_floor;
    params.covariance_floor = 1e-3;
    EXPECT_EQ(merge_similar_segments(f, {1200}, params, gmm), std::vector<int>({1200}))
        << refinement_floor;
  }
}

}  // namespace
}  // namespace mocapseg
