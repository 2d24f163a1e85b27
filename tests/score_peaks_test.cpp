// ScorePeakPicker: the peaks it makes final are exactly those of the definition (non-maximum
// suppression with a fixed radius: at least the threshold, higher than every value up to
// min_separation - 1 frames before, at least every value as far after), reported online in order,
// whatever the confirmation; a confirmed peak is superseded by a higher one before it is final.
#include "mocapseg/score_peaks.hpp"

#include <gtest/gtest.h>

#include <random>

namespace mocapseg {
namespace {

/// The definition, by brute force over the whole curve.
std::vector<Candidate> peaks_by_definition(const Eigen::VectorXd& score, double threshold,
                                           int separation, int half_width, int reach_before = -1) {
  const auto n = static_cast<int>(score.size());
  half_width = std::min(half_width, separation - 1);
  reach_before = reach_before < 0 ? half_width : std::min(reach_before, separation - 1);
  std::vector<Candidate> peaks;
  for (int t = 1; t + 1 < n; ++t) {
    bool peak = score[t] >= threshold;
    for (int u = std::max(0, t - separation + 1); peak && u < t; ++u) peak = score[u] < score[t];
    for (int u = t + 1; peak && u < std::min(n, t + separation); ++u) peak = score[u] <= score[t];
    if (!peak) continue;
    int first = t, last = t;
    while (first > 0 && t - first < reach_before && score[first - 1] >= 0.5 * score[t]) --first;
    while (last + 1 < n && last - t < half_width && score[last + 1] >= 0.5 * score[t]) ++last;
    peaks.push_back({t, {first, last}});
  }
  return peaks;
}

/// A bumpy curve: smoothed noise with bumps of random height, plateaus (rounded values) and ties.
Eigen::VectorXd bumpy_curve(std::uint32_t seed, int frames) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Eigen::VectorXd curve(frames);
  double level = 0, velocity = 0;
  for (int t = 0; t < frames; ++t) {
    velocity = 0.9 * velocity + 0.2 * (uniform(random) - 0.5);
    level = std::max(0.0, level + velocity);
    curve[t] = std::round(level * 8) / 8;
  }
  return curve;
}

TEST(ScorePeaks, OfflinePeaksAreTheDefinitionsOnRandomCurves) {
  for (std::uint32_t seed = 1; seed <= 40; ++seed) {
    const Eigen::VectorXd curve = bumpy_curve(seed, 3000);
    ASSERT_GE(peaks_by_definition(curve, 1.0, 30, 60).size(), 3u) << "seed " << seed;
    for (const int separation : {2, 30, 180}) {
      const std::vector<Candidate> expected = peaks_by_definition(curve, 1.0, separation, 60);
      EXPECT_EQ(score_peaks(curve, ScorePeakPicker(1.0, separation, 60)), expected)
          << "seed " << seed << ", separation " << separation;
      // Confirmation only says when a stream may act on a peak, not which peaks there are.
      for (const int confirmation : {1, separation / 3, separation / 2})
        EXPECT_EQ(score_peaks(curve, ScorePeakPicker(1.0, separation, 60, confirmation)), expected)
            << "seed " << seed << ", separation " << separation << ", confirmation "
            << confirmation;
      // A pending region that may reach further back than forward.
      EXPECT_EQ(score_peaks(curve, ScorePeakPicker(1.0, separation, 60, 0, 150)),
                peaks_by_definition(curve, 1.0, separation, 60, 150))
          << "seed " << seed << ", separation " << separation;
    }
  }
}

// A score that ramps up through a gradual change: with a reach back, the window follows the ramp
// as far back as the peak's radius, and forward only `max_half_width`; without, both ways.
TEST(ScorePeaks, TheWindowReachesBackAlongARampFurtherThanForward) {
  Eigen::VectorXd curve = Eigen::VectorXd::Zero(600);
  for (int t = 100; t <= 300; ++t) curve[t] = 1.0 + (t - 100) / 200.0;  // 1.0 .. 2.0 at 300
  for (int t = 301; t < 600; ++t) curve[t] = 1.5;                        // stays above half ahead
  const std::vector<Candidate> peaks = score_peaks(curve, ScorePeakPicker(1.5, 180, 60, 0, 500));
  ASSERT_EQ(peaks.size(), 1u);
  EXPECT_EQ(peaks[0], (Candidate{300, {300 - 179, 300 + 60}}));
  EXPECT_EQ(score_peaks(curve, ScorePeakPicker(1.5, 180, 60)),
            (std::vector<Candidate>{{300, {240, 360}}}));
}

TEST(ScorePeaks, AConfirmedPeakIsSupersededByAHigherOneBeforeItIsFinal) {
  // A peak of 3 at frame 2, confirmed 3 frames later; a higher value at frame 7 is still within
  // the separation of 10, so it supersedes it, and is final 9 frames after its own frame.
  std::vector<double> curve(20, 0.0);
  curve[1] = 1, curve[2] = 3, curve[3] = 2, curve[7] = 4;
  ScorePeakPicker picker(2.0, 10, 1, 3);
  EXPECT_EQ(picker.confirmation(), 3);
  std::vector<std::pair<int, ScorePeakPicker::Update>> updates;
  for (std::size_t t = 0; t < curve.size(); ++t)
    if (const auto update = picker.push(curve[t])) updates.emplace_back(static_cast<int>(t), *update);
  ASSERT_EQ(updates.size(), 5u);
  EXPECT_TRUE(updates[0].second.fresh);
  EXPECT_EQ(updates[1].first, 5);
  EXPECT_TRUE(updates[1].second.confirmed);
  EXPECT_FALSE(updates[1].second.final);
  EXPECT_EQ(updates[1].second.candidate, (Candidate{2, {2, 3}}));
  EXPECT_EQ(updates[2].first, 7);
  EXPECT_TRUE(updates[2].second.fresh && updates[2].second.supersedes);
  EXPECT_FALSE(updates[2].second.confirmed);
  EXPECT_EQ(updates[3].first, 10);
  EXPECT_TRUE(updates[3].second.confirmed && !updates[3].second.final);
  EXPECT_EQ(updates[4].first, 16);
  EXPECT_TRUE(updates[4].second.final && !updates[4].second.supersedes);
  EXPECT_EQ(updates[4].second.candidate.frame, 7);
  // The next peak starts unconfirmed: a higher value just after it moves it, superseding nothing.
  EXPECT_TRUE(picker.push(3)->fresh);
  const auto moved = picker.push(3.5);
  ASSERT_TRUE(moved);
  EXPECT_FALSE(moved->fresh || moved->supersedes);
}

TEST(ScorePeaks, OnlineAPeakIsFreshThenMovesThenFinalAtItsDelay) {
  ScorePeakPicker picker(2.0, 10, 3);
  EXPECT_EQ(picker.delay(), 9);
  const std::vector<double> curve = {0, 1, 2.5, 3, 2, 1, 0, 0, 2.8, 0, 0, 0, 0, 0};
  std::vector<std::pair<int, ScorePeakPicker::Update>> updates;
  for (std::size_t t = 0; t < curve.size(); ++t)
    if (const auto update = picker.push(curve[t])) updates.emplace_back(static_cast<int>(t), *update);
  ASSERT_EQ(updates.size(), 3u);
  EXPECT_EQ(updates[0].first, 2);  // above the threshold, higher than all before: reported at once
  EXPECT_TRUE(updates[0].second.fresh);
  EXPECT_EQ(updates[1].first, 3);  // a higher value moves it
  EXPECT_FALSE(updates[1].second.fresh);
  EXPECT_EQ(updates[1].second.candidate.frame, 3);
  EXPECT_FALSE(updates[1].second.final);
  EXPECT_EQ(updates[2].first, 12);  // 8 (2.8) is lower and within 10 frames: suppressed
  EXPECT_TRUE(updates[2].second.final);
  // Half of 3 is 1.5: frames 2..4 stay above it (the window's at most 3 either side).
  EXPECT_EQ(updates[2].second.candidate, (Candidate{3, {2, 4}}));
  EXPECT_FALSE(picker.finish());
}

TEST(ScorePeaks, OfEqualValuesTheEarlierWinsAndTheLastFrameIsNoPeak) {
  Eigen::VectorXd ties(9);
  ties << 0, 3, 0, 3, 0, 0, 0, 0, 0;
  EXPECT_EQ(score_peaks(ties, ScorePeakPicker(1.0, 4, 0)),
            (std::vector<Candidate>{{1, {1, 1}}}));
  Eigen::VectorXd rising(5);
  rising << 0, 1, 2, 3, 4;
  EXPECT_TRUE(score_peaks(rising, ScorePeakPicker(1.0, 10, 2)).empty());
  Eigen::VectorXd low(5);
  low << 0, 0.5, 0.9, 0.5, 0;
  EXPECT_TRUE(score_peaks(low, ScorePeakPicker(1.0, 10, 2)).empty());
}

TEST(ScorePeaks, ASeparationBelowTwoCountsAsTwoAndANegativeWindowIsRefused) {
  EXPECT_EQ(ScorePeakPicker(1.0, 0, 0).delay(), 1);
  EXPECT_EQ(ScorePeakPicker(1.0, 10, 0).confirmation(), 9);      // none: when final
  EXPECT_EQ(ScorePeakPicker(1.0, 10, 0, 25).confirmation(), 9);  // past final: when final
  EXPECT_EQ(ScorePeakPicker(1.0, 10, 6, 3).confirmation(), 6);   // its window known first
  EXPECT_THROW(ScorePeakPicker(1.0, 10, -1), std::invalid_argument);
}

}  // namespace
}  // namespace mocapseg
