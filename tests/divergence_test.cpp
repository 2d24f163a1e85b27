// The two-window divergence detector on synthetic feature streams with known change points.
#include "mocapseg/divergence.hpp"

#include <gtest/gtest.h>

#include "mocapseg/score_peaks.hpp"
#include "synthetic_features.hpp"

namespace mocapseg {
namespace {

std::vector<Candidate> detect(const TakeFeatures& f) {
  const DivergenceParams params;
  return score_peaks(divergence_score(f, params),
                     ScorePeakPicker(params.threshold, 180, params.window));
}

TEST(DivergenceDetector, MeanChangeIsCutAtItsFrame) {
  const auto f = synthetic(1200, [](int t, int) { return t < 600 ? 0.0 : 1.0; },
                           [](int, int) { return 0.3; });
  const auto cuts = detect(f);
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_NEAR(cuts[0].frame, 600, 6);
}

TEST(DivergenceDetector, VarianceChangeIsCut) {
  const auto f = synthetic(1200, [](int, int) { return 0.0; },
                           [](int t, int) { return t < 500 ? 0.1 : 0.6; });
  const auto cuts = detect(f);
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_NEAR(cuts[0].frame, 500, 10);
}

TEST(DivergenceDetector, ChangeInOneDimensionOnlyIsCut) {
  const auto f = synthetic(1200, [](int t, int d) { return d == 4 && t >= 700 ? 3.0 : 0.0; },
                           [](int, int) { return 0.3; });
  const auto cuts = detect(f);
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_NEAR(cuts[0].frame, 700, 10);
}

TEST(DivergenceDetector, SlowDriftIsNotCut) {
  // The same total change as the mean step, spread over the whole take: a window's mean moves
  // by a third of the frame-to-frame spread, as a behaviour's slow variation does.
  const auto f = synthetic(1200, [](int t, int) { return t / 1200.0; },
                           [](int, int) { return 0.3; });
  EXPECT_TRUE(detect(f).empty());
}

TEST(DivergenceDetector, ScoreIsTheSameInAnyUnits) {
  auto f = synthetic(900, [](int t, int) { return t < 450 ? 0.0 : 1.0; },
                     [](int, int) { return 0.3; });
  const Eigen::VectorXd before = divergence_score(f, DivergenceParams{});
  f.angles *= 57.29577951308232;  // radians to degrees
  f.distances *= 1000.0;          // metres to millimetres
  const Eigen::VectorXd after = divergence_score(f, DivergenceParams{});
  EXPECT_LT((before - after).cwiseAbs().maxCoeff(), 1e-6 * before.cwiseAbs().maxCoeff());
}

}  // namespace
}  // namespace mocapseg
