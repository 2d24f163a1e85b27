// Steady-state streaming allocates nothing per frame: counted with a replaced global operator
// new. Frames that emit events, start a refinement (its snapshot) or decide one (running it,
// when it is not on a worker thread) may allocate; all others must not.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <numbers>
#include <random>
#include <vector>

#include "data_paths.hpp"
#include "mocapseg/streaming.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

// GCC inlines these deletes where it sees a `new` and, taking that for the library's, warns that
// free() does not match it; here both sides are this file's malloc-based replacements.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace mocapseg {
namespace {

class StreamingAllocation : public ::testing::TestWithParam<Method> {};

INSTANTIATE_TEST_SUITE_P(Detectors, StreamingAllocation,
                         ::testing::Values(Method::paper, Method::recurrence, Method::divergence),
                         [](const ::testing::TestParamInfo<Method>& param) {
                           return to_string(param.param);
                         });

/// The counter sees allocations at all (a replaced operator new that is not called would make
/// every count below pass).
void expect_the_counter_counts() {
  const long counted = g_allocations.load();
  int* volatile probe = new int(1);  // volatile: the allocation cannot be elided
  delete probe;
  ASSERT_EQ(g_allocations.load(), counted + 1);
}

/// Pushes one frame and, unless it is eventful (it emits an event, or starts or decides a
/// refinement) or still warming up, adds what it allocated to the quiet frames' count.
struct QuietFrames {
  long frames = 0, allocations = 0;

  template <class Push>
  const std::vector<BoundaryEvent>& push(const StreamingSegmenter& segmenter, bool warming_up,
                                         Push push_one) {
    const long before = g_allocations.load();
    const int started = segmenter.refinements_started();
    const int decided = segmenter.refinements_decided();
    const std::vector<BoundaryEvent>& events = push_one();
    const long allocated = g_allocations.load() - before;
    const bool eventful = !events.empty() || segmenter.refinements_started() != started ||
                          segmenter.refinements_decided() != decided;
    if (!warming_up && !eventful) {
      ++frames;
      allocations += allocated;
    }
    return events;
  }
};

TEST_P(StreamingAllocation, FramesWithoutEventsAllocateNothingAfterWarmUp) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  ASSERT_NO_FATAL_FAILURE(expect_the_counter_counts());
  const Skeleton skeleton = read_asf(testing::data_path("cmu/14.asf"));
  const Motion motion = read_amc(testing::data_path("cmu/14_14.amc"), skeleton);
  StreamParams params;
  params.segmenter.method = GetParam();
  StreamingSegmenter segmenter(skeleton, params);
  const int warm_up = 1200;
  QuietFrames quiet;
  for (int t = 0; t < motion.frames(); ++t)
    (void)quiet.push(segmenter, t < warm_up, [&]() -> const std::vector<BoundaryEvent>& {
      return segmenter.push({motion.channels.row(t).data(), t, t / kCmuFps});
    });
  EXPECT_GT(quiet.frames, 3000);
  EXPECT_EQ(quiet.allocations, 0);
}

// A session long enough to retire more boundaries than the list of retired ones first holds
// (1024): it grows on the frames that make a change, never on a quiet one. Two postures
// alternate every 4 s, far beyond the shortest history (11 s), for 1,100 changes (about 73
// minutes).
TEST(StreamingAllocationLongSession, RetiringMoreBoundariesThanFirstReservedAllocatesOnlyOnEvents) {
  ASSERT_NO_FATAL_FAILURE(expect_the_counter_counts());
  StreamParams params;
  params.history = minimum_history(params);
  StreamingSegmenter segmenter(params);
  const int behaviour = 480, changes = 1100, warm_up = 1200;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 0.05);
  FeatureRow angles, distances;
  QuietFrames quiet;
  int announced = 0;
  for (int t = 0; t < behaviour * (changes + 1); ++t) {
    const double posture = (t / behaviour) % 2 == 0 ? 0.0 : 1.0;
    for (int d = 0; d < kFeatureDims; ++d) {
      // The two postures differ in every dimension, and each moves through a cycle of 1 s.
      const double cycle = 0.3 * std::sin(2 * std::numbers::pi * (t / 120.0 + d / 24.0));
      angles[d] = posture + cycle + noise(rng);
      distances[d] = 0.5 * (1.0 - posture + cycle) + noise(rng);
    }
    const auto& events =
        quiet.push(segmenter, t < warm_up, [&]() -> const std::vector<BoundaryEvent>& {
          return segmenter.push_features(angles, distances, t / kCmuFps);
        });
    for (const BoundaryEvent& e : events) announced += e.type == EventType::provisional;
  }
  EXPECT_GT(announced, 1024 + 16);
  EXPECT_EQ(quiet.allocations, 0) << quiet.frames << " quiet frames";
}

}  // namespace
}  // namespace mocapseg
