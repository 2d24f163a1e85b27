#include "mocapseg/coarse.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "mocapseg/ccf.hpp"

namespace mocapseg {
namespace {

/// A periodic motion (period 100 frames) whose level jumps at known frames, as a CCF does when the
/// behaviour changes.
Eigen::VectorXd levels_with_cycles(const std::vector<std::pair<int, double>>& pieces, int frames) {
  Eigen::VectorXd signal(frames);
  for (int t = 0; t < frames; ++t) {
    double level = 0;
    for (const auto& [start, value] : pieces)
      if (t >= start) level = value;
    signal[t] = level + 10.0 * std::sin(2.0 * 3.14159265358979 * t / 100.0);
  }
  return normalise_to_180(gaussian_smooth(signal, 7.0));
}

TEST(Extrema, FindsPeaksAndTroughsOfASine) {
  Eigen::VectorXd signal(400);
  for (int t = 0; t < 400; ++t) signal[t] = std::sin(2.0 * 3.14159265358979 * t / 100.0);
  const auto maxima = local_maxima(signal);
  const auto minima = local_minima(signal);
  ASSERT_EQ(maxima.size(), 4u);
  ASSERT_EQ(minima.size(), 4u);
  EXPECT_EQ(maxima[0].frame, 25);
  EXPECT_EQ(minima[0].frame, 75);
}

TEST(Extrema, HysteresisDropsSmallWiggles) {
  Eigen::VectorXd signal(300);
  for (int t = 0; t < 300; ++t)
    signal[t] = 50.0 * std::sin(2.0 * 3.14159265358979 * t / 150.0) + 0.5 * std::sin(t * 1.3);
  EXPECT_GT(local_maxima(signal).size(), 2u);
  EXPECT_EQ(local_maxima(signal, 10.0).size(), 2u);
}

TEST(CoarseSegmentation, CutsAtKnownLevelChanges) {
  const Eigen::VectorXd ccf = levels_with_cycles({{0, 0.0}, {800, 60.0}, {1500, 20.0}}, 2200);
  CoarseParams params;
  const auto candidates = coarse_segment(ccf, params);
  ASSERT_EQ(candidates.size(), 2u);
  EXPECT_NEAR(candidates[0].frame, 800, 60);
  EXPECT_NEAR(candidates[1].frame, 1500, 60);
  for (const Candidate& c : candidates) EXPECT_TRUE(c.window.contains(c.frame));
}

TEST(CoarseSegmentation, ConstantBehaviourGivesNoCut) {
  const Eigen::VectorXd ccf = levels_with_cycles({{0, 0.0}}, 1500);
  EXPECT_TRUE(coarse_segment(ccf, CoarseParams{}).empty());
}

TEST(CoarseSegmentation, LiteralTestIsDegenerateOnTheScale) {
  // |zstd - zmean| > tval is almost always true on [0, 180]: it cuts a steady motion many times.
  const Eigen::VectorXd ccf = levels_with_cycles({{0, 0.0}}, 1500);
  CoarseParams params;
  params.test = RunTest::literal;
  params.min_segment = 0;
  EXPECT_GT(coarse_segment(ccf, params).size(), 5u);
}

TEST(CoarseSegmentation, StdTestCutsBetweenTheExtremaItSeparates) {
  std::vector<Extremum> maxima = {{100, 10}, {200, 11}, {300, 10}, {400, 90}, {500, 91}};
  CoarseParams params;
  params.tval = 15;
  const auto cuts = cut_extrema(maxima, params);
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_EQ(cuts[0].window, (Interval{300, 400}));
  EXPECT_EQ(cuts[0].frame, 350);
}

TEST(CoarseSegmentation, OverlappingMaximumAndMinimumCutsMerge) {
  const Eigen::VectorXd flat = Eigen::VectorXd::Zero(1000);
  CoarseParams params;
  params.min_segment = 0;
  const auto merged =
      combine_cuts({{350, {300, 400}}}, {{380, {350, 450}}, {800, {780, 820}}}, flat, params);
  ASSERT_EQ(merged.size(), 2u);
  EXPECT_EQ(merged[0].window, (Interval{350, 400}));
  EXPECT_EQ(merged[1].frame, 800);
}

TEST(MinSegment, ShortSegmentMergesIntoCloserNeighbour) {
  Eigen::VectorXd level(1000);
  level.segment(0, 400).setConstant(10);
  level.segment(400, 50).setConstant(80);   // short, closer to the right neighbour
  level.segment(450, 550).setConstant(100);
  const auto kept = enforce_min_segment({{400, {400, 400}}, {450, {450, 450}}}, level, 120);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept[0].frame, 400);
}

// A pose has many dimensions: the nearer neighbour is the nearer in all of them at once (the
// scale-free detectors' rule after refinement). Here the short segment is nearer the left one
// in the first dimension alone, and nearer the right one in both; boundaries come as frames.
TEST(MinSegment, ShortSegmentMergesIntoTheNeighbourOfNearerMeanPose) {
  Eigen::MatrixXd pose(1000, 2);
  pose.topRows(400).rowwise() = Eigen::RowVector2d(0.0, 0.0);
  pose.middleRows(400, 50).rowwise() = Eigen::RowVector2d(0.4, 1.0);  // short
  pose.bottomRows(550).rowwise() = Eigen::RowVector2d(1.0, 1.0);
  EXPECT_EQ(enforce_min_segment(std::vector<int>{400, 450}, pose, 120), std::vector<int>{400});
  EXPECT_EQ(enforce_min_segment(std::vector<int>{400, 450}, pose.leftCols(1), 120),
            std::vector<int>{450});
}

TEST(MinSegment, EdgeSegmentsMergeInward) {
  const Eigen::VectorXd level = Eigen::VectorXd::Zero(1000);
  const auto kept = enforce_min_segment({{30, {30, 30}}, {500, {500, 500}}, {980, {980, 980}}},
                                        level, 120);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept[0].frame, 500);
}

TEST(RunTestNames, RoundTrip) {
  for (RunTest t : {RunTest::std_dev, RunTest::deviation, RunTest::literal})
    EXPECT_EQ(parse_run_test(to_string(t)), t);
  EXPECT_THROW((void)parse_run_test("nope"), std::invalid_argument);
}

}  // namespace
}  // namespace mocapseg
