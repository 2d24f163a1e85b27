// Frame-count parameters name durations in 120-fps frames; at_frame_rate turns them into the
// source's frames and leaves every rate-free parameter alone.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "mocapseg/streaming.hpp"

namespace mocapseg {
namespace {

TEST(FramesAtRate, RoundsToTheNearestFrameAndKeepsAPositiveCountPositive) {
  EXPECT_EQ(frames_at_rate(300, 120), 300);
  EXPECT_EQ(frames_at_rate(300, 60), 150);
  EXPECT_EQ(frames_at_rate(300, 240), 600);
  EXPECT_EQ(frames_at_rate(300, 100), 250);
  EXPECT_EQ(frames_at_rate(4, 100), 3);  // 3.33
  EXPECT_EQ(frames_at_rate(1, 30), 1);   // 0.25 would be no frame at all
  EXPECT_EQ(frames_at_rate(0, 60), 0);   // "none" stays none
  for (const double bad : {0.0, -60.0, std::numeric_limits<double>::quiet_NaN(),
                           std::numeric_limits<double>::infinity()})
    EXPECT_THROW((void)frames_at_rate(300, bad), std::invalid_argument) << bad;
}

TEST(FramesAtRate, RefusesACountBeyondAnIntAtAnAbsurdRate) {
  EXPECT_EQ(frames_at_rate(1, 1e9), 8333333);  // a BVH Frame Time of 1e-9 s
  try {
    (void)frames_at_rate(600, 1e9);  // 5e9 frames
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("frame 600 at 120 fps"), std::string::npos)
        << error.what();
  }
  EXPECT_THROW((void)frames_at_rate(std::numeric_limits<int>::max(), 240), std::invalid_argument);
  EXPECT_THROW((void)at_frame_rate(StreamParams{}, 1e9), std::invalid_argument);
}

TEST(RescaleFrame, KeepsTheTimeBothWays) {
  EXPECT_EQ(rescale_frame(150, 60, 120), 300);
  EXPECT_EQ(rescale_frame(-150, 60, 120), -300);
  EXPECT_EQ(rescale_frame(41, 100, 120), 49);  // 49.2
  EXPECT_THROW((void)rescale_frame(2, 1e-9, 120), std::invalid_argument);     // 2.4e11
  EXPECT_THROW((void)rescale_frame(-2, 1e-9, 120), std::invalid_argument);
  EXPECT_THROW((void)rescale_frame(2, 120, 0), std::invalid_argument);
}

// A duration beyond kMaxDurationFrames is refused before it is scaled: at a high rate, or summed
// with others for the stream's history, it would overflow an int.
TEST(AtFrameRate, RefusesADurationBeyondTheLongestAParameterMayName) {
  StreamParams params;
  params.segmenter.refine.context = kMaxDurationFrames;
  EXPECT_NO_THROW(static_cast<void>(at_frame_rate(params, kMaxFrameRate)));
  params.segmenter.refine.context = kMaxDurationFrames + 1;
  EXPECT_THROW(static_cast<void>(at_frame_rate(params, 120)), std::invalid_argument);
  params = StreamParams{};
  params.segmenter.ccf.sigma = std::nan("");
  EXPECT_THROW(static_cast<void>(at_frame_rate(params, 120)), std::invalid_argument);
  params = StreamParams{};
  params.min_side = kMaxDurationFrames + 1;
  EXPECT_THROW(static_cast<void>(at_frame_rate(params, 120)), std::invalid_argument);
}

TEST(AtFrameRate, At120TheParametersAreUnchanged) {
  const StreamParams defaults;
  EXPECT_EQ(to_json(at_frame_rate(defaults, 120)), to_json(defaults));
}

TEST(AtFrameRate, ScalesEveryFrameCountAndNothingElse) {
  const StreamParams defaults;
  const StreamParams half = at_frame_rate(defaults, 60);
  const SegmenterParams& s = half.segmenter;
  const SegmenterParams& d = defaults.segmenter;
  EXPECT_EQ(s.recurrence.before, d.recurrence.before / 2);
  EXPECT_EQ(s.recurrence.after, d.recurrence.after / 2);
  EXPECT_EQ(s.recurrence.step, d.recurrence.step / 2);
  EXPECT_EQ(s.recurrence.exclusion, d.recurrence.exclusion / 2);
  EXPECT_EQ(s.recurrence.pending, d.recurrence.pending / 2);
  EXPECT_EQ(s.recurrence.confirmation, d.recurrence.confirmation / 2);
  EXPECT_EQ(s.divergence.window, d.divergence.window / 2);
  EXPECT_EQ(s.coarse.min_segment, d.coarse.min_segment / 2);
  EXPECT_EQ(s.regions.pair_gap, d.regions.pair_gap / 2);
  EXPECT_EQ(s.refine.context, d.refine.context / 2);
  EXPECT_EQ(s.verify.sample_step, d.verify.sample_step / 2);
  EXPECT_DOUBLE_EQ(s.ccf.sigma, d.ccf.sigma / 2);
  EXPECT_EQ(s.ccf.ppca_window, d.ccf.ppca_window / 2);
  EXPECT_EQ(s.ccf.normalise_window, d.ccf.normalise_window / 2);
  EXPECT_EQ(s.ccf.resolve_every, d.ccf.resolve_every / 2);
  EXPECT_EQ(s.pca.initial_frames, d.pca.initial_frames / 2);
  EXPECT_EQ(s.pca.lag, d.pca.lag / 2);
  EXPECT_EQ(s.pca.first_test, d.pca.first_test / 2);
  EXPECT_EQ(s.ppca.initial_frames, d.ppca.initial_frames / 2);
  EXPECT_EQ(s.ppca.window, d.ppca.window / 2);
  EXPECT_EQ(s.ppca.step, d.ppca.step / 2);
  EXPECT_EQ(half.stable_frames, defaults.stable_frames / 2);
  EXPECT_EQ(half.min_side, defaults.min_side / 2);
  EXPECT_EQ(half.refine_delay, defaults.refine_delay / 2);
  // Rate-free: thresholds, counts, capacities.
  EXPECT_EQ(half.history, defaults.history);
  EXPECT_EQ(s.refine.gmm.max_iterations, d.refine.gmm.max_iterations);
  EXPECT_DOUBLE_EQ(s.recurrence.threshold, d.recurrence.threshold);
  EXPECT_DOUBLE_EQ(s.verify.min_divergence, d.verify.min_divergence);
  EXPECT_DOUBLE_EQ(s.verify.min_novelty, d.verify.min_novelty);
  EXPECT_DOUBLE_EQ(s.coarse.tval, d.coarse.tval);
  EXPECT_EQ(s.ccf.ppca.q, d.ccf.ppca.q);
  EXPECT_EQ(s.refine.gmm.components, d.refine.gmm.components);
  EXPECT_THROW((void)at_frame_rate(defaults, 0), std::invalid_argument);
}

}  // namespace
}  // namespace mocapseg
