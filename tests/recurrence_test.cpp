// The recurrence detector on synthetic feature streams with known change points.
#include "mocapseg/recurrence.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "mocapseg/divergence.hpp"
#include "mocapseg/score_peaks.hpp"
#include "synthetic_features.hpp"

namespace mocapseg {
namespace {

std::vector<Candidate> detect(const TakeFeatures& f, RecurrenceParams params = {}) {
  return score_peaks(recurrence_score(f, params),
                     ScorePeakPicker(params.threshold, 180, params.pending, params.confirmation));
}

TEST(RecurrenceDetector, MeanChangeIsCutAtItsFrame) {
  const auto f = synthetic(1200, [](int t, int) { return t < 600 ? 0.0 : 1.0; },
                           [](int, int) { return 0.3; });
  const auto cuts = detect(f);
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_NEAR(cuts[0].frame, 600, RecurrenceParams{}.step);
}

TEST(RecurrenceDetector, VarianceChangeIsCut) {
  // Four features swing with the same mean before and after frame 500, ten times wider after
  // (an arm that starts to wave). Motion is a trajectory, not fresh noise every frame: the swing is
  // periodic (0.5 s) under a little noise. (Independent noise whose spread grows in every
  // dimension is a weak signal for nearest-pose distances: in 24-D every such pose is far from
  // every other.)
  TakeFeatures f = synthetic(1200, [](int, int) { return 0.0; }, [](int, int) { return 0.02; });
  for (int t = 0; t < f.frames(); ++t)
    for (int d = 0; d < 4; ++d)
      f.angles(t, d) += (t < 500 ? 0.08 : 0.8) * std::sin(2 * std::numbers::pi * (t + 15 * d) / 60);
  const auto cuts = detect(f);
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_NEAR(cuts[0].frame, 500, 12);
}

TEST(RecurrenceDetector, ChangeInOneDimensionOnlyIsCut) {
  const auto f = synthetic(1200, [](int t, int d) { return d == 4 && t >= 700 ? 4.0 : 0.0; },
                           [](int, int) { return 0.3; });
  const auto cuts = detect(f);
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_NEAR(cuts[0].frame, 700, 12);
}

TEST(RecurrenceDetector, SlowDriftIsNotCut) {
  const auto f = synthetic(1200, [](int t, int) { return t / 1200.0; },
                           [](int, int) { return 0.3; });
  EXPECT_TRUE(detect(f).empty());
}

/// Knee raises, one leg at a time, each raise 1.6 s: a window of 2.5 s before a frame can hold
/// only the other leg's raise. Angle features 4 and 5 are the left and right knee (kAnglePairs).
TakeFeatures alternating_knee_raises(int frames) {
  TakeFeatures f = synthetic(frames, [](int, int) { return 0.0; }, [](int, int) { return 0.05; });
  constexpr int kRaise = 192;
  for (int t = 0; t < frames; ++t) {
    const int knee = (t / kRaise) % 2 == 0 ? 4 : 5;
    f.angles(t, knee) += 1.5 * std::sin(std::numbers::pi * (t % kRaise) / kRaise);
  }
  return f;
}

TEST(RecurrenceDetector, AlternatingSidesAreOneBehaviourWhenMirrored) {
  const auto f = alternating_knee_raises(1500);
  EXPECT_TRUE(detect(f).empty());
  RecurrenceParams unmirrored;
  unmirrored.mirror = false;
  EXPECT_FALSE(detect(f, unmirrored).empty()) << "the test must need the mirror";
}

TEST(RecurrenceDetector, ScoreIsTheSameInAnyUnits) {
  auto f = synthetic(900, [](int t, int) { return t < 450 ? 0.0 : 1.0; },
                     [](int, int) { return 0.3; });
  const Eigen::VectorXd before = recurrence_score(f, RecurrenceParams{});
  f.angles *= 10.0;
  f.distances *= 10.0;  // a ratio of distances: one scale for the whole pose cancels
  const Eigen::VectorXd after = recurrence_score(f, RecurrenceParams{});
  EXPECT_LT((before - after).cwiseAbs().maxCoeff(), 1e-9 * before.cwiseAbs().maxCoeff());
}

/// A slow, smooth swing (6 s a cycle, longer than both windows): 0.2 s of it covers less path
/// than the default path exclusion, so the path decides which poses are the same moment.
TakeFeatures slow_swing() {
  TakeFeatures f = synthetic(2400, [](int, int) { return 0.0; }, [](int, int) { return 0.0; });
  for (int t = 0; t < f.frames(); ++t)
    for (int d = 0; d < 4; ++d)
      f.angles(t, d) = 0.5 * std::sin(2 * std::numbers::pi * (t + 180.0 * d) / 720);
  return f;
}

TEST(RecurrenceDetector, PosesNearerAlongTheMotionThanThePathExclusionAreNotNeighbours) {
  auto f = slow_swing();
  RecurrenceParams time_alone;
  time_alone.path_exclusion = 0;
  const Eigen::VectorXd by_time = recurrence_score(f, time_alone);
  const Eigen::VectorXd by_path = recurrence_score(f, RecurrenceParams{});
  // Leaving out the poses the motion has barely moved from makes the within distance larger,
  // never smaller, so the score can only fall.
  EXPECT_GT((by_time - by_path).maxCoeff(), 0.5) << "the path must matter for this motion";
  EXPECT_GE((by_time - by_path).minCoeff(), -1e-12);
  // The path exclusion is a length in the poses' own units: scaled with them, it gives the same
  // score; left as it is, it excludes less of the larger motion.
  f.angles *= 10.0;
  RecurrenceParams scaled;
  scaled.path_exclusion *= 10.0;
  const Eigen::VectorXd in_other_units = recurrence_score(f, scaled);
  EXPECT_LT((in_other_units - by_path).cwiseAbs().maxCoeff(), 1e-9 * by_path.maxCoeff());
  EXPECT_GT((recurrence_score(f, RecurrenceParams{}) - by_path).cwiseAbs().maxCoeff(), 0.5);
}

TEST(RecurrenceDetector, RejectsANegativeOrNonFinitePathExclusion) {
  for (const double length : {-0.1, std::nan(""), std::numeric_limits<double>::infinity()}) {
    RecurrenceParams params;
    params.path_exclusion = length;
    EXPECT_THROW(RecurrenceDetector{params}, std::invalid_argument) << length;
  }
}

TEST(RecurrenceDetector, ScoreOfAFrameComesAfterItsLookAhead) {
  const auto f = synthetic(1000, [](int t, int) { return t < 500 ? 0.0 : 1.0; },
                           [](int, int) { return 0.3; });
  const RecurrenceParams params;
  RecurrenceDetector detector(params);
  int scored = 0;
  for (int t = 0; t < f.frames(); ++t) {
    const auto score = detector.push(f.angles.row(t), f.distances.row(t));
    if (!score) continue;
    ++scored;
    // Window B is the `after` frames from the scored one: its last sample is the frame pushed.
    EXPECT_EQ(score->frame, t - params.after + params.step) << "pushed frame " << t;
    EXPECT_EQ(score->frame % params.step, 0);
  }
  EXPECT_GT(scored, 100);
  for (const auto& late : detector.finish())
    EXPECT_GT(late.frame, f.frames() - params.after) << "finish() scores only the cut-short tail";
}

TEST(RecurrenceDetector, RejectsWindowsShorterThanTwoSamples) {
  RecurrenceParams params;
  params.after = params.step;
  EXPECT_THROW(RecurrenceDetector{params}, std::invalid_argument);
}

// It keeps a distance for every two samples of its windows: windows that would need gigabytes
// for them are refused with the count, not left to fail allocating.
TEST(RecurrenceDetector, RejectsWindowsOfMoreSamplesThanItKeepsDistancesFor) {
  RecurrenceParams params;
  params.before = 4096 * params.step - params.after;
  EXPECT_NO_THROW(RecurrenceDetector{params});
  params.before += params.step;
  try {
    RecurrenceDetector refused(params);
    ADD_FAILURE() << "windows of 4097 samples accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("hold 4097 samples"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mocapseg
