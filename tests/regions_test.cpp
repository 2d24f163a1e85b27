#include "mocapseg/regions.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "mocapseg/refine.hpp"
#include "synthetic_features.hpp"

namespace mocapseg {
namespace {

Candidate at(int frame) { return {frame, {frame, frame}}; }

TEST(Regions, ReproducesThePapersSeq1Example) {
  // Paper section 4, 1-based: A = [1,601],[602,1009],[1010,1600]; B = [1,447],[448,1140],
  // [1141,1600] give C = [1,447],[602,1009],[1141,1600] and P = [448,601],[1010,1140].
  RegionParams params;
  params.pair_gap = 200;
  const Regions r = build_regions({at(601), at(1009)}, {at(447), at(1140)}, 1600, params);
  ASSERT_EQ(r.confidence.size(), 3u);
  ASSERT_EQ(r.pending.size(), 2u);
  EXPECT_EQ(r.confidence[0], (Interval{0, 446}));
  EXPECT_EQ(r.confidence[1], (Interval{601, 1008}));
  EXPECT_EQ(r.confidence[2], (Interval{1140, 1599}));
  EXPECT_EQ(r.pending[0].frames, (Interval{447, 600}));
  EXPECT_EQ(r.pending[1].frames, (Interval{1009, 1139}));
  EXPECT_TRUE(r.pending[0].angle && r.pending[0].distance);
}

TEST(Regions, UnequalCountsKeepUnpairedCandidatesWithTheirWindow) {
  RegionParams params;
  const Regions r = build_regions({{500, {450, 550}}}, {{520, {480, 560}}, {1200, {1150, 1260}}},
                                  2000, params);
  ASSERT_EQ(r.pending.size(), 2u);
  EXPECT_TRUE(r.pending[0].angle && r.pending[0].distance);
  EXPECT_EQ(r.pending[1].frames, (Interval{1150, 1260}));
  EXPECT_FALSE(r.pending[1].angle);
  EXPECT_TRUE(r.pending[1].distance);
  EXPECT_EQ(r.confidence.size(), 3u);

  params.keep_unpaired = false;
  EXPECT_EQ(build_regions({{500, {450, 550}}}, {{520, {480, 560}}, {1200, {1150, 1260}}}, 2000,
                          params).pending.size(), 1u);
}

TEST(Regions, ConfidenceAndPendingTileTheTake) {
  const Regions r = build_regions({{100, {50, 190}}, {180, {150, 260}}}, {{140, {20, 300}}}, 400,
                                  RegionParams{});
  int next = 0;
  for (std::size_t k = 0; k < r.pending.size(); ++k) {
    EXPECT_EQ(r.confidence[k].start, next);
    EXPECT_GE(r.confidence[k].length(), 1);
    EXPECT_EQ(r.pending[k].frames.start, r.confidence[k].end + 1);
    next = r.pending[k].frames.end + 1;
  }
  EXPECT_EQ(r.confidence.back().start, next);
  EXPECT_EQ(r.confidence.back().end, 399);
}

TEST(Regions, OverlappingPendingRegionsAreSeparatedAtTheMidpointOfTheirChanges) {
  // Two score peaks 200 frames apart whose windows reach 179 back and 60 on: they overlap. The
  // midpoint of the peaks is 500; the left region ends before it anyway.
  PendingRegion left{{221, 460}, 400, true, true};
  PendingRegion right{{421, 660}, 600, true, true};
  separate_neighbours(left, right);
  EXPECT_EQ(left.frames, (Interval{221, 460}));
  EXPECT_EQ(right.frames, (Interval{501, 660}));
  // Reaching past the midpoint: both clipped to it.
  PendingRegion wide{{221, 560}, 400, true, true};
  PendingRegion next{{421, 660}, 600, true, true};
  separate_neighbours(wide, next);
  EXPECT_EQ(wide.frames, (Interval{221, 499}));
  EXPECT_EQ(next.frames, (Interval{501, 660}));
  // Apart already: untouched.
  PendingRegion far{{800, 900}, 850, true, true};
  separate_neighbours(right, far);
  EXPECT_EQ(right.frames, (Interval{501, 660}));
  EXPECT_EQ(far.frames, (Interval{800, 900}));
  // The offline regions separate the same way.
  const Regions regions =
      build_fused_regions({{400, {221, 460}}, {600, {421, 660}}}, 2000);
  ASSERT_EQ(regions.pending.size(), 2u);
  EXPECT_EQ(regions.pending[0].frames, (Interval{221, 460}));
  EXPECT_EQ(regions.pending[1].frames, (Interval{501, 660}));
}

TEST(MatchNearest, PairsNearestFirstWithoutCrossing) {
  const auto pairs = match_nearest({100, 200}, {190, 400}, 120);
  ASSERT_EQ(pairs.size(), 1u);  // 200-190 first; 100-400 is too far
  EXPECT_EQ(pairs[0], (std::pair<int, int>{1, 0}));
  EXPECT_TRUE(match_nearest({}, {5}, 10).empty());
}

TEST(TableTwo, FourCases) {
  // Case 1 and 2: both features agree.
  EXPECT_TRUE(half_belongs_to_left(-10, -20, -5, -9));
  EXPECT_FALSE(half_belongs_to_left(-20, -10, -9, -5));
  // Case 3: A says k by 10, D says k+1 by 4 -> k.
  EXPECT_TRUE(half_belongs_to_left(-10, -20, -9, -5));
  // Case 3: A says k by 2, D says k+1 by 4 -> k+1.
  EXPECT_FALSE(half_belongs_to_left(-10, -12, -9, -5));
  // Case 4: A says k+1 by 10, D says k by 4 -> k+1.
  EXPECT_FALSE(half_belongs_to_left(-20, -10, -5, -9));
  // Case 4: A says k+1 by 2, D says k by 4 -> k.
  EXPECT_TRUE(half_belongs_to_left(-12, -10, -5, -9));
}

PendingLikelihoods step_likelihoods(int n, int change) {
  PendingLikelihoods l;
  for (int i = 0; i < n; ++i) {
    const bool left = i < change;
    l.angle_left.push_back(left ? -1.0 : -5.0);
    l.angle_right.push_back(left ? -5.0 : -1.0);
    l.distance_left.push_back(left ? -2.0 : -3.0);
    l.distance_right.push_back(left ? -3.0 : -2.0);
  }
  return l;
}

TEST(Refinement, LikelihoodSplitFindsTheChangeToTheFrame) {
  const Interval pending{1000, 1099};
  EXPECT_EQ(refine_one(pending, step_likelihoods(100, 37), RefineMode::likelihood, 1050), 1037);
  EXPECT_EQ(refine_one(pending, step_likelihoods(100, 0), RefineMode::likelihood, 1050), 1000);
  EXPECT_EQ(refine_one(pending, step_likelihoods(100, 100), RefineMode::likelihood, 1050), 1100);
}

TEST(Refinement, HalvesCanOnlySayStartMiddleOrEnd) {
  const Interval pending{1000, 1099};
  EXPECT_EQ(refine_one(pending, step_likelihoods(100, 37), RefineMode::halves, 1010), 1050);
  EXPECT_EQ(refine_one(pending, step_likelihoods(100, 100), RefineMode::halves, 1010), 1100);
  EXPECT_EQ(refine_one(pending, step_likelihoods(100, 0), RefineMode::halves, 1010), 1000);
  EXPECT_EQ(refine_one(pending, step_likelihoods(100, 37), RefineMode::none, 1010), 1010);
}

// A cyclic behaviour, then another in other dimensions, changing at frame 1537 inside the
// pending region 1500..1599: both model-based splits find it to within a cycle's noise.
TEST(Refinement, LikelihoodAndNearestPoseSplitsFindACyclicChange) {
  constexpr int kChange = 1537;
  const TakeFeatures f = synthetic(
      3000,
      [](int t, int d) {
        const double phase = 2 * M_PI * t / 100.0;
        const int plane = t < kChange ? 0 : 2;
        if (d == plane) return std::cos(phase);
        if (d == plane + 1) return std::sin(phase);
        return 0.0;
      },
      [](int, int) { return 0.05; });
  Regions regions;
  regions.confidence = {{0, 1499}, {1600, 2999}};
  regions.pending = {{{1500, 1599}, 1550, true, true}};
  for (const RefineMode mode : {RefineMode::likelihood, RefineMode::nearest}) {
    RefineParams params;
    params.mode = mode;
    params.context = 240;
    const std::vector<int> boundaries = refine_boundaries(f, regions, params);
    ASSERT_EQ(boundaries.size(), 1u);
    EXPECT_NEAR(boundaries[0], kChange, 3) << to_string(mode);
  }
}

// A fast cycle through pose 0 (frames before 1520), the actor then standing still at pose 0 for
// 30 frames, then standing still at a pose 0.05 away. The still stretch holds a pose the cycle
// passed through, but the motion of the stand that follows: compared as poses only it goes to
// the cycle (boundary after it), compared as poses in motion to the stand (boundary before it,
// within the motion lag, where the frames' motion still mixes both).
TEST(Refinement, NearestSplitGivesAStillStretchToTheMotionItContinues) {
  constexpr int kStill = 1520, kStand = 1550;
  const TakeFeatures f = synthetic(
      3000,
      [](int t, int d) {
        if (t < kStill) return d == 0 ? std::sin(2 * M_PI * t / 40.0) : 0.0;
        return t >= kStand && d == 1 ? 0.05 : 0.0;
      },
      [](int, int) { return 0.0; });
  Regions regions;
  regions.confidence = {{0, 1499}, {1600, 2999}};
  regions.pending = {{{1500, 1599}, 1550, true, true}};
  RefineParams poses_only;
  poses_only.motion_lag = 0;
  EXPECT_EQ(refine_boundaries(f, regions, poses_only), std::vector<int>{kStand});
  const RefineParams in_motion;
  ASSERT_EQ(in_motion.motion_lag, 24);
  const std::vector<int> boundary = refine_boundaries(f, regions, in_motion);
  ASSERT_EQ(boundary.size(), 1u);
  EXPECT_GE(boundary[0], kStill);
  EXPECT_LE(boundary[0], kStill + in_motion.motion_lag);
}

TEST(Refinement, NearestIsANamedMode) {
  EXPECT_EQ(parse_refine_mode("nearest"), RefineMode::nearest);
  EXPECT_EQ(to_string(RefineMode::nearest), "nearest");
  EXPECT_THROW((void)parse_refine_mode("nearby"), std::invalid_argument);
}

}  // namespace
}  // namespace mocapseg
