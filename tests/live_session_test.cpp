// The live runtime's recording of a take (SessionOptions::record), which --clips cuts at take end:
// every frame segmented, in order, with the values the segmenter used.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "data_paths.hpp"
#include "mocapseg/acclaim.hpp"
#include "mocapseg/runtime/live_session.hpp"
#include "mocapseg/sinks/fanout.hpp"

namespace mocapseg::runtime {
namespace {

TEST(LiveSessionRecording, HoldsEveryFrameSegmentedWithANonFiniteValueHeldAsSegmented) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton skeleton = read_asf(testing::data_path("cmu/13.asf"));
  const Motion motion = read_amc(testing::data_path("cmu/13_30.amc"), skeleton, 400);
  ChannelRows sent = motion.channels;
  sent(200, 3) = std::numeric_limits<double>::quiet_NaN();  // a device's bad value
  sinks::EventFanout fanout;
  SessionOptions options;
  options.overflow = OverflowPolicy::block;  // every frame processed
  options.record = true;
  LiveSession session(skeleton, options, fanout);
  for (int f = 0; f < sent.rows(); ++f) session.on_frame({sent.row(f).data(), f, 0.0});
  session.finish();
  const ChannelRows recorded = session.recorded_frames();
  ASSERT_EQ(recorded.rows(), motion.frames());
  ASSERT_EQ(recorded.cols(), skeleton.channels);
  ChannelRows expected = motion.channels;
  expected(200, 3) = motion.channels(199, 3);  // the channel's last finite value
  EXPECT_TRUE(recorded == expected);
  EXPECT_EQ(session.stats().frames_repaired, 1u);
}

TEST(LiveSessionRecording, RecordsNothingUnlessAsked) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton skeleton = read_asf(testing::data_path("cmu/13.asf"));
  const Motion motion = read_amc(testing::data_path("cmu/13_30.amc"), skeleton, 50);
  sinks::EventFanout fanout;
  SessionOptions options;
  options.overflow = OverflowPolicy::block;
  LiveSession session(skeleton, options, fanout);
  for (int f = 0; f < motion.frames(); ++f)
    session.on_frame({motion.channels.row(f).data(), f, 0.0});
  session.finish();
  EXPECT_EQ(session.recorded_frames().rows(), 0);
}

}  // namespace
}  // namespace mocapseg::runtime
