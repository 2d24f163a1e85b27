// The live runtime's recording of a take (SessionOptions::record): every frame segmented, in
// order, with the values the segmenter used; and the clips (--clips) cut from it as the take goes.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <thread>

#include "data_paths.hpp"
#include "mocapseg/acclaim.hpp"
#include "mocapseg/runtime/live_session.hpp"
#include "mocapseg/sinks/fanout.hpp"
#include "mocapseg/sinks/live_clips.hpp"
#include "mocapseg/sinks/sidecar.hpp"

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

/// The frames of the clips <folder>/<take>.segment-0.amc, -1, ... that exist, in order.
std::vector<ChannelRows> read_clips(const std::filesystem::path& folder, const Skeleton& skeleton) {
  std::vector<ChannelRows> clips;
  for (std::size_t k = 0;; ++k) {
    const auto path = folder / ("14_14.segment-" + std::to_string(k) + ".amc");
    if (!std::filesystem::exists(path)) return clips;
    clips.push_back(read_amc(path.string(), skeleton).channels);
  }
}

/// Reads the take's clips when the `end` event reaches it, as a consumer acting on it would.
class ClipsAtTheEnd : public sinks::EventSink {
 public:
  ClipsAtTheEnd(std::filesystem::path folder, const Skeleton& skeleton)
      : folder_(std::move(folder)), skeleton_(skeleton) {}
  void deliver(const sinks::EventPtr& event) noexcept override {
    if (event->line.find("\"type\":\"end\"") != std::string::npos)
      clips = read_clips(folder_, skeleton_);
  }
  std::vector<ChannelRows> clips;  // read on the sink's thread; look after EventFanout::stop()

 private:
  std::filesystem::path folder_;
  const Skeleton& skeleton_;
};

TEST(LiveSessionClips, EachClosedSegmentIsOnDiskWhileTheTakeGoesOnAndTheFinalClipsBeforeItEnds) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton skeleton = read_asf(testing::data_path("cmu/14.asf"));
  const Motion motion = read_amc(testing::data_path("cmu/14_14.amc"), skeleton);
  const auto folder = std::filesystem::temp_directory_path() / "mocapseg_live_session_clips";
  std::filesystem::remove_all(folder);
  sinks::EventFanout fanout;
  const auto at_end = std::make_shared<ClipsAtTheEnd>(folder, skeleton);
  fanout.add_sink(at_end);
  SessionOptions options;
  options.overflow = OverflowPolicy::block;
  // A slow disk: each clip takes 30 ms more to write, so that an end event sent before the
  // final clips were on disk would find them missing or stale.
  const sinks::ClipFormat amc = sinks::amc_clips(skeleton);
  const sinks::ClipFormat slow{amc.extension, [amc](std::ostream& out, const auto& rows) {
                                 std::this_thread::sleep_for(std::chrono::milliseconds(30));
                                 amc.write(out, rows);
                               }};
  options.clips = std::make_shared<sinks::LiveClips>(folder.string(), "14_14", slow);
  LiveSession session(skeleton, options, fanout);
  const int midway = 3000;  // 25 s in: four of the take's changes are behind it
  for (int f = 0; f < midway; ++f) session.on_frame({motion.channels.row(f).data(), f, 0.0});
  while (session.stats().frames_processed < static_cast<std::uint64_t>(midway))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  options.clips->flush();
  // The clips so far are the take's first frames, cut at the refined boundaries, up to a frame
  // already captured.
  const std::vector<ChannelRows> so_far = read_clips(folder, skeleton);
  ASSERT_GE(so_far.size(), 3u);
  Eigen::Index start = 0;
  for (const ChannelRows& clip : so_far) {
    ASSERT_LE(start + clip.rows(), midway);
    EXPECT_TRUE(clip == motion.channels.middleRows(start, clip.rows()));
    start += clip.rows();
  }
  for (int f = midway; f < motion.frames(); ++f)
    session.on_frame({motion.channels.row(f).data(), f, 0.0});
  session.finish();
  fanout.stop();
  EXPECT_NO_THROW(options.clips->flush());
  // The clips a consumer of the end event found: the session wrote its final clips first.
  const std::vector<Interval> segments = session.segments();
  const std::vector<ChannelRows>& final_clips = at_end->clips;
  ASSERT_EQ(final_clips.size(), segments.size());
  for (std::size_t k = 0; k < segments.size(); ++k)
    EXPECT_TRUE(final_clips[k] ==
                motion.channels.middleRows(segments[k].start, segments[k].length()))
        << "segment " << k;
  std::filesystem::remove_all(folder);
}

/// Notes whether the take's files were written when its `end` event arrived.
class EndWitness : public sinks::EventSink {
 public:
  explicit EndWitness(const std::atomic<bool>& written) : written_(written) {}
  void deliver(const sinks::EventPtr& event) noexcept override {
    if (event->line.find("\"type\":\"end\"") != std::string::npos)
      written_at_end = written_.load() ? 1 : 0;
  }
  int written_at_end = -1;  // -1: no end event; read after EventFanout::stop()

 private:
  const std::atomic<bool>& written_;
};

TEST(LiveSessionTakeFiles, AreWrittenWithTheWholeSegmentationBeforeTheEndEventGoesOut) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton skeleton = read_asf(testing::data_path("cmu/13.asf"));
  const Motion motion = read_amc(testing::data_path("cmu/13_30.amc"), skeleton);
  std::atomic<bool> written{false};
  std::vector<Interval> written_segments;
  sinks::EventFanout fanout;
  const auto witness = std::make_shared<EndWitness>(written);
  fanout.add_sink(witness);
  SessionOptions options;
  options.overflow = OverflowPolicy::block;
  options.before_end = [&](const std::vector<Interval>& segments) {
    // A slow disk: an end event sent before this returned would find nothing written.
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    written_segments = segments;
    written.store(true);
  };
  LiveSession session(skeleton, options, fanout);
  for (int f = 0; f < motion.frames(); ++f)
    session.on_frame({motion.channels.row(f).data(), f, 0.0});
  session.finish();
  fanout.stop();
  EXPECT_EQ(witness->written_at_end, 1);
  EXPECT_EQ(written_segments, session.segments());
  EXPECT_EQ(written_segments.size(), 5u);
}

}  // namespace
}  // namespace mocapseg::runtime
