// The streaming segmenter's event contract, on a real take pushed frame by frame.
#include "mocapseg/streaming.hpp"

#include <gtest/gtest.h>

#include <map>
#include <set>

#include "data_paths.hpp"

namespace mocapseg {
namespace {

std::vector<BoundaryEvent> stream_take(const Skeleton& skeleton, const Motion& motion,
                                       StreamingSegmenter& segmenter) {
  std::vector<BoundaryEvent> events;
  for (int t = 0; t < motion.frames(); ++t) {
    const auto& out = segmenter.push({motion.channels.row(t).data(), t, t / kCmuFps});
    events.insert(events.end(), out.begin(), out.end());
  }
  const auto& out = segmenter.finish();
  events.insert(events.end(), out.begin(), out.end());
  (void)skeleton;
  return events;
}

class StreamingOnTake : public ::testing::Test {
 protected:
  void SetUp() override {
    MOCAPSEG_REQUIRE_SHARED_DATA();
    skeleton_ = read_asf(testing::data_path("cmu/13.asf"));
    motion_ = read_amc(testing::data_path("cmu/13_30.amc"), skeleton_);
  }
  Skeleton skeleton_;
  Motion motion_;
};

TEST_F(StreamingOnTake, EveryRefinedOrRetractedIdWasProvisionalFirstAndIdsAreNotReused) {
  StreamingSegmenter segmenter(skeleton_, StreamParams{});
  const auto events = stream_take(skeleton_, motion_, segmenter);
  std::set<int> provisional, decided;
  int last_emitted = 0;
  for (const BoundaryEvent& e : events) {
    EXPECT_GE(e.emitted_at, last_emitted);  // events come out in frame order
    last_emitted = e.emitted_at;
    if (e.type == EventType::provisional) {
      EXPECT_TRUE(provisional.insert(e.id).second) << "id " << e.id << " reused";
      EXPECT_LE(e.frame, e.emitted_at);
    } else if (e.type == EventType::refined || e.type == EventType::retracted) {
      EXPECT_TRUE(provisional.count(e.id)) << "id " << e.id << " decided before provisional";
      EXPECT_TRUE(decided.insert(e.id).second) << "id " << e.id << " decided twice";
    }
  }
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().type, EventType::end);
  EXPECT_EQ(decided, provisional);  // the end flushes every pending boundary
}

TEST_F(StreamingOnTake, SegmentsCoverTheTakeAndMatchRefinedEvents) {
  StreamingSegmenter segmenter(skeleton_, StreamParams{});
  const auto events = stream_take(skeleton_, motion_, segmenter);
  std::vector<int> refined;
  for (const BoundaryEvent& e : events)
    if (e.type == EventType::refined) refined.push_back(e.frame);
  std::sort(refined.begin(), refined.end());
  const auto segments = segmenter.segments();
  EXPECT_EQ(boundaries_from_segments(segments), refined);
  EXPECT_EQ(segments.front().start, 0);
  EXPECT_EQ(segments.back().end, motion_.frames() - 1);
}

TEST_F(StreamingOnTake, SameInputGivesIdenticalEvents) {
  StreamingSegmenter first(skeleton_, StreamParams{}), second(skeleton_, StreamParams{});
  const auto a = stream_take(skeleton_, motion_, first);
  const auto b = stream_take(skeleton_, motion_, second);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].type, b[i].type);
    EXPECT_EQ(a[i].id, b[i].id);
    EXPECT_EQ(a[i].frame, b[i].frame);
    EXPECT_EQ(a[i].emitted_at, b[i].emitted_at);
  }
}

}  // namespace
}  // namespace mocapseg
