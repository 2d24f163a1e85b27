// prefix_stability: a bounded look-ahead settles each boundary at a fixed delay; a detector with
// global steps (the paper's [0, 180] range over the whole take, paper-whole-take) takes
// boundaries back.
#include "mocapseg/stability.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>

#include "synthetic_features.hpp"

namespace mocapseg {
namespace {

SegmenterParams with_method(Method method) {
  SegmenterParams params;
  params.method = method;
  return params;
}

TEST(PrefixStability, AScaleFreeDetectorSettlesEachChangeWithinItsLookAhead) {
  const auto f = synthetic(1200, [](int t, int) { return t < 600 ? 0.0 : 1.0; },
                           [](int, int) { return 0.3; });
  const SegmenterParams params = with_method(Method::divergence);
  const PrefixStabilityParams stability;
  const PrefixStability result = prefix_stability(f, params, stability);
  ASSERT_EQ(result.boundaries.size(), 1u);
  const StableBoundary& b = result.boundaries[0];
  EXPECT_NEAR(b.frame, 600, 6);
  EXPECT_GT(b.stable_from, b.frame);  // no prefix ending before a change can find it
  EXPECT_LE(b.stable_from, b.frame + params.divergence.window + stability.step);
  EXPECT_TRUE(result.transient.empty());
  EXPECT_EQ(result.prefixes, 1 + (1200 - 360 + stability.step - 1) / stability.step);
}

// A small change, then a far larger one: until the larger one comes, the small one spans the
// whole [0, 180] range; after it, the small one is a few units of it.
TEST(PrefixStability, ThePapersWholeTakeRangeTakesAnEarlyBoundaryBack) {
  const auto f = synthetic(2400,
                           [](int t, int) { return t < 600 ? 0.0 : t < 1500 ? 1.0 : 20.0; },
                           [](int, int) { return 0.3; });
  const PrefixStability paper = prefix_stability(f, with_method(Method::paper_whole_take), {});
  const auto near = [](int frame, int at) { return std::abs(frame - at) <= 60; };
  for (const StableBoundary& b : paper.boundaries) EXPECT_FALSE(near(b.frame, 600)) << b.frame;
  EXPECT_TRUE(std::any_of(paper.transient.begin(), paper.transient.end(),
                          [&](int frame) { return near(frame, 600); }));
  // A scale-free detector keeps both, each settled within its look-ahead.
  const SegmenterParams params = with_method(Method::divergence);
  const PrefixStability divergence = prefix_stability(f, params, {});
  ASSERT_EQ(divergence.boundaries.size(), 2u);
  EXPECT_TRUE(near(divergence.boundaries[0].frame, 600));
  EXPECT_TRUE(near(divergence.boundaries[1].frame, 1500));
  for (const StableBoundary& b : divergence.boundaries)
    EXPECT_LE(b.stable_from - b.frame, params.divergence.window + PrefixStabilityParams{}.step);
}

TEST(PrefixStability, MethodsWithoutADetectionStageAndBadStepsAreRefused) {
  const auto f = synthetic(600, [](int, int) { return 0.0; }, [](int, int) { return 0.3; });
  EXPECT_THROW((void)prefix_stability(f, with_method(Method::pca), {}), std::invalid_argument);
  EXPECT_THROW((void)prefix_stability(f, with_method(Method::paper), {0, 60}),
               std::invalid_argument);
}

}  // namespace
}  // namespace mocapseg
