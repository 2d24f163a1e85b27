// The streaming segmenter's event contract, on a real take pushed frame by frame.
#include "mocapseg/streaming.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "data_paths.hpp"
#include "synthetic_features.hpp"

namespace mocapseg {
namespace {

/// Retractions before the end of the take of boundaries refined first (a superseded peak).
int retractions_after_refining(const std::vector<BoundaryEvent>& events, int frames) {
  std::set<int> refined;
  int count = 0;
  for (const BoundaryEvent& e : events) {
    if (e.type == EventType::refined) refined.insert(e.id);
    if (e.type == EventType::retracted && e.emitted_at < frames - 1 && refined.count(e.id)) ++count;
  }
  return count;
}

struct LoadedTake {
  Skeleton skeleton;
  Motion motion;
};

LoadedTake read_shared_take(const testing::SharedTake& take) {
  Skeleton skeleton = read_asf(testing::data_path("cmu/" + take.subject + ".asf"));
  Motion motion = read_amc(testing::data_path("cmu/" + take.take + ".amc"), skeleton);
  return {std::move(skeleton), std::move(motion)};
}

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

/// Each streaming detector (the paper's, recurrence, divergence) on CMU 13_30.
class StreamingOnTake : public ::testing::TestWithParam<Method> {
 protected:
  void SetUp() override {
    MOCAPSEG_REQUIRE_SHARED_DATA();
    skeleton_ = read_asf(testing::data_path("cmu/13.asf"));
    motion_ = read_amc(testing::data_path("cmu/13_30.amc"), skeleton_);
    params_.segmenter.method = GetParam();
  }
  Skeleton skeleton_;
  Motion motion_;
  StreamParams params_;
};

INSTANTIATE_TEST_SUITE_P(Detectors, StreamingOnTake,
                         ::testing::Values(Method::paper, Method::recurrence, Method::divergence),
                         [](const ::testing::TestParamInfo<Method>& param) {
                           return to_string(param.param);
                         });

TEST_P(StreamingOnTake, EveryRefinedOrRetractedIdWasProvisionalFirstAndIdsAreNotReused) {
  StreamingSegmenter segmenter(skeleton_, params_);
  const auto events = stream_take(skeleton_, motion_, segmenter);
  // provisional, then refined or retracted; a refined boundary may be refined again (a
  // revision) or retracted; nothing follows a retraction.
  std::set<int> provisional, refined, retracted;
  int last_emitted = 0;
  for (const BoundaryEvent& e : events) {
    EXPECT_GE(e.emitted_at, last_emitted);  // events come out in frame order
    last_emitted = e.emitted_at;
    if (e.type == EventType::end) continue;
    EXPECT_FALSE(retracted.count(e.id)) << "id " << e.id << " after its retraction";
    if (e.type == EventType::provisional) {
      EXPECT_TRUE(provisional.insert(e.id).second) << "id " << e.id << " reused";
      EXPECT_LE(e.frame, e.emitted_at);
      continue;
    }
    EXPECT_TRUE(provisional.count(e.id)) << "id " << e.id << " decided before provisional";
    if (e.type == EventType::refined)
      refined.insert(e.id);
    else
      retracted.insert(e.id);
  }
  std::set<int> decided = refined;
  decided.insert(retracted.begin(), retracted.end());
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().type, EventType::end);
  EXPECT_EQ(decided, provisional);  // the end flushes every pending boundary
}

TEST_P(StreamingOnTake, SegmentsCoverTheTakeAndMatchRefinedEvents) {
  StreamingSegmenter segmenter(skeleton_, params_);
  const auto events = stream_take(skeleton_, motion_, segmenter);
  std::map<int, int> refined;  // id -> frame, of the boundaries never retracted
  for (const BoundaryEvent& e : events) {
    if (e.type == EventType::refined) refined[e.id] = e.frame;
    if (e.type == EventType::retracted) refined.erase(e.id);
  }
  std::vector<int> frames;
  for (const auto& [id, frame] : refined) frames.push_back(frame);
  std::sort(frames.begin(), frames.end());
  const auto segments = segmenter.segments();
  EXPECT_EQ(boundaries_from_segments(segments), frames);
  EXPECT_EQ(segments.front().start, 0);
  EXPECT_EQ(segments.back().end, motion_.frames() - 1);
}

TEST_P(StreamingOnTake, SameInputGivesIdenticalEvents) {
  StreamingSegmenter first(skeleton_, params_), second(skeleton_, params_);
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

// A device's NaN must not end the stream or poison its windows: each non-finite value holds the
// channel's last finite one, which is what the segmentation then equals.
TEST_P(StreamingOnTake, NonFiniteValuesHoldTheLastFiniteOneAndAreCounted) {
  Motion broken = motion_, held = motion_;
  for (int t = 1000; t < 1003; ++t) {
    broken.channels(t, 5) = std::numeric_limits<double>::quiet_NaN();
    held.channels(t, 5) = motion_.channels(999, 5);
  }
  broken.channels(1500, 0) = std::numeric_limits<double>::infinity();
  held.channels(1500, 0) = motion_.channels(1499, 0);
  StreamingSegmenter repaired(skeleton_, params_), reference(skeleton_, params_);
  (void)stream_take(skeleton_, broken, repaired);
  (void)stream_take(skeleton_, held, reference);
  EXPECT_EQ(repaired.repaired_frames(), 4);
  EXPECT_EQ(reference.repaired_frames(), 0);
  EXPECT_EQ(repaired.segments(), reference.segments());
  EXPECT_GE(repaired.segments().size(), 2u);
}

// A live view draws what latest_curves() holds as curve_description() says: the CCFs (two, on
// [0, 180]) or the score (one, with its threshold), lagging by the detector's look-ahead.
TEST_P(StreamingOnTake, LatestCurvesAreTheDetectorsAndLagByItsLookAhead) {
  StreamingSegmenter segmenter(skeleton_, params_);
  for (int t = 0; t < 1200; ++t) (void)segmenter.push({motion_.channels.row(t).data(), t, 0.0});
  const nlohmann::json description = segmenter.curve_description();
  const CurvePoint latest = segmenter.latest_curves();
  const SegmenterParams& p = params_.segmenter;
  switch (GetParam()) {
    case Method::paper:
      EXPECT_EQ(description["names"].size(), 2u);
      EXPECT_EQ(description["max"], 180.0);
      EXPECT_TRUE(description["threshold"].is_null());
      EXPECT_EQ(latest.frame, 1199 - static_cast<int>(std::ceil(3 * p.ccf.sigma)));
      EXPECT_GE(latest.first, 0.0);
      EXPECT_LE(latest.first, 180.0);
      break;
    case Method::recurrence:
      EXPECT_EQ(description["names"],
                nlohmann::json({"recurrence score (across / within nearest-pose distance)"}));
      EXPECT_EQ(description["threshold"], p.recurrence.threshold);
      // Scored on every step-th frame: the newest sample is the last such frame pushed.
      EXPECT_EQ(latest.frame, 1199 / p.recurrence.step * p.recurrence.step -
                                  (p.recurrence.after - p.recurrence.step));
      EXPECT_GT(latest.first, 0.0);
      break;
    default:
      EXPECT_EQ(description["names"], nlohmann::json({"divergence score (nats/dim)"}));
      EXPECT_EQ(description["threshold"], p.divergence.threshold);
      EXPECT_EQ(latest.frame, 1199 - (p.divergence.window - 1));
      EXPECT_GT(latest.first, 0.0);
  }
}

// Refinement can move two boundaries closer than the minimum segment (on 14_14 the paper's
// stream refined two 127 frames apart); the end of the take merges such a segment away, as offline.
TEST_P(StreamingOnTake, EverySegmentAtTheEndIsAtLeastTheMinimumLong) {
  const Skeleton skeleton = read_asf(testing::data_path("cmu/14.asf"));
  const Motion motion = read_amc(testing::data_path("cmu/14_14.amc"), skeleton);
  StreamingSegmenter segmenter(skeleton, params_);
  (void)stream_take(skeleton, motion, segmenter);
  const auto segments = segmenter.segments();
  ASSERT_GE(segments.size(), 4u);
  for (const Interval& s : segments)
    EXPECT_GE(s.length(), params_.segmenter.coarse.min_segment) << s.start << ".." << s.end;
}

// Two changes whose pending regions leave less than L frames between them bound each other's
// side: the side cannot grow, so refinement must not wait for it (it waited to the end of the
// take: 86_01's paper stream refined five boundaries there, one 35 s late).
TEST_P(StreamingOnTake, EveryBoundaryIsDecidedBeforeTheEndUnlessItIsNearIt) {
  const Skeleton skeleton = read_asf(testing::data_path("cmu/86.asf"));
  const Motion motion = read_amc(testing::data_path("cmu/86_01.amc"), skeleton);
  StreamingSegmenter segmenter(skeleton, params_);
  const auto events = stream_take(skeleton, motion, segmenter);
  const int last_frame = motion.frames() - 1;
  // Near the end: the provisional delay, S, L, a pending region and the refinement delay.
  const int near_end = last_frame - static_cast<int>(4 * kCmuFps);
  std::map<int, int> provisional_at;  // id -> frame
  std::set<int> decided_before_end;
  for (const BoundaryEvent& e : events) {
    if (e.type == EventType::provisional) provisional_at[e.id] = e.frame;
    else if (e.type != EventType::end && e.emitted_at < last_frame) decided_before_end.insert(e.id);
  }
  int checked = 0;
  for (const auto& [id, frame] : provisional_at) {
    if (frame >= near_end) continue;
    ++checked;
    EXPECT_TRUE(decided_before_end.count(id)) << "boundary " << id << " at " << frame
                                              << " waited for the end of the take";
  }
  EXPECT_GE(checked, 4);
}

// With the defaults (the recurrence detector, the nearest-pose split over 2 s of each side),
// offline is the stream run to its end: the same segments, to the frame; with the divergence
// detector too, and with the paper's, whose offline segmenter is its stream fed the take's
// features (here the stream computes them from the frames' channels). A boundary is refined
// once its right side has L frames and revised on offline's 2 s, or before the next change is
// found and revised once it is: on 14_14 the twist's recurrence cuts come 250-300 frames
// apart, so at least one is revised there.
TEST(StreamingDefaults, EndWithTheOfflineSegmentation) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  for (const auto& [asf, amc] : {std::pair{"cmu/13.asf", "cmu/13_30.amc"},
                                 std::pair{"cmu/14.asf", "cmu/14_14.amc"},
                                 std::pair{"cmu/86.asf", "cmu/86_01.amc"}}) {
    const Skeleton skeleton = read_asf(testing::data_path(asf));
    const Motion motion = read_amc(testing::data_path(amc), skeleton);
    const TakeFeatures features = compute_features(skeleton, motion);
    for (const Method method : {Method::recurrence, Method::divergence, Method::paper}) {
      StreamParams params;
      params.segmenter.method = method;
      StreamingSegmenter segmenter(skeleton, params);
      std::map<int, int> refined_events;  // id -> how many
      for (const BoundaryEvent& e : stream_take(skeleton, motion, segmenter))
        if (e.type == EventType::refined) ++refined_events[e.id];
      const Segmentation offline = segment_take(features, params.segmenter);
      EXPECT_EQ(boundaries_from_segments(segmenter.segments()), offline.boundaries)
          << amc << ", " << to_string(method);
      EXPECT_GE(offline.boundaries.size(), 2u) << amc << ", " << to_string(method);
      if (method != Method::recurrence) continue;
      const auto revised = std::count_if(refined_events.begin(), refined_events.end(),
                                         [](const auto& id_count) { return id_count.second > 1; });
      if (std::string(amc) == "cmu/14_14.amc") {
        EXPECT_GE(revised, 1);
      }
    }
  }
}

/// With a 5 s window A and a 2.5 s minimum segment, 14_14's arm circles end in a ramp of the
/// recurrence score: a peak (3595) and a higher one within the minimum segment after it (3856),
/// which supersedes the first. With poses 0.2 s apart never one moment (the default until
/// 2026-12-18): with the path exclusion there is none to supersede.
StreamParams with_a_superseded_peak_on_14_14() {
  StreamParams params;
  params.segmenter.recurrence.before = 600;
  params.segmenter.coarse.min_segment = 300;
  params.segmenter.recurrence.path_exclusion = 0;
  return params;
}

// The stream refines a recurrence peak once it is confirmed (1 s), before it is final (1.5 s): a
// higher score in between supersedes it (with_a_superseded_peak_on_14_14). The stream refines the
// first, retracts it when the second comes, and ends as offline whatever the confirmation.
TEST(StreamingRecurrence, ASupersededPeakIsRetractedAndTheEndDoesNotDependOnTheConfirmation) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto [skeleton, motion] = read_shared_take(testing::kSharedTakes[1]);  // 14_14
  StreamParams params = with_a_superseded_peak_on_14_14();
  const Segmentation offline = segment_take(compute_features(skeleton, motion), params.segmenter);
  for (const int confirmation : {0, 60, 120}) {
    params.segmenter.recurrence.confirmation = confirmation;
    StreamingSegmenter segmenter(skeleton, params);
    const int superseded =
        retractions_after_refining(stream_take(skeleton, motion, segmenter), motion.frames());
    EXPECT_EQ(boundaries_from_segments(segmenter.segments()), offline.boundaries)
        << "confirmation " << confirmation;
    // Symmetric confirmation (0: when final) never refines a peak that is then superseded.
    EXPECT_EQ(superseded > 0, confirmation > 0) << "confirmation " << confirmation;
  }
}

// Refinements on a worker thread (the live runtime's) end in the events of refinements run at
// their due frame. With a 2 s refinement delay, the peak with_a_superseded_peak_on_14_14 makes is
// superseded while its refinement is still under way: erased with a job running.
TEST(StreamingRecurrence, RefinementsOnAWorkerThreadEndInTheSameEvents) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto [skeleton, motion] = read_shared_take(testing::kSharedTakes[1]);  // 14_14
  StreamParams params = with_a_superseded_peak_on_14_14();
  params.segmenter.recurrence.confirmation = 60;
  params.refine_delay = 240;
  StreamingSegmenter inline_segmenter(skeleton, params);
  const std::vector<BoundaryEvent> events = stream_take(skeleton, motion, inline_segmenter);
  params.async_refinement = true;
  StreamingSegmenter threaded(skeleton, params);
  const std::vector<BoundaryEvent> threaded_events = stream_take(skeleton, motion, threaded);
  EXPECT_EQ(threaded.refinements_started(), inline_segmenter.refinements_started());
  EXPECT_GT(threaded.refinements_started(), threaded.refinements_decided());  // some abandoned
  ASSERT_EQ(threaded_events.size(), events.size());
  for (std::size_t k = 0; k < events.size(); ++k) {
    EXPECT_EQ(threaded_events[k].type, events[k].type) << k;
    EXPECT_EQ(threaded_events[k].id, events[k].id) << k;
    EXPECT_EQ(threaded_events[k].frame, events[k].frame) << k;
    EXPECT_EQ(threaded_events[k].emitted_at, events[k].emitted_at) << k;
  }
}

// Offline verifies each boundary on the frames its refinement modelled, bounded by the next
// change's pending region. The stream can refine a boundary before that change is found, on a
// right side that reaches into it: a verification that fails there is decided again once that
// side is final. With a 2.5 s window B (and the pending regions, confirmation and divergence
// threshold of the defaults until 2026-12-18), 14_14's arm circles have such a boundary (a false
// cut near 2950, which offline keeps): the stream retracted it until 2026-12-18.
TEST(StreamingRecurrence, AFailedVerificationIsDecidedOnTheSideOfflineModels) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto [skeleton, motion] = read_shared_take(testing::kSharedTakes[1]);  // 14_14
  StreamParams params;
  params.segmenter.recurrence.after = 300;
  params.segmenter.recurrence.pending_before = 0;
  params.segmenter.recurrence.confirmation = 120;
  params.segmenter.verify.min_divergence = 1500;
  params.segmenter.verify.covariance_floor = 1e-3;
  const Segmentation offline = segment_take(compute_features(skeleton, motion), params.segmenter);
  ASSERT_TRUE(std::any_of(offline.boundaries.begin(), offline.boundaries.end(),
                          [](int b) { return b >= 2888 && b <= 2985; }));
  StreamingSegmenter segmenter(skeleton, params);
  (void)stream_take(skeleton, motion, segmenter);
  EXPECT_EQ(boundaries_from_segments(segmenter.segments()), offline.boundaries);
}

// Offline refines every boundary between the pending regions of all candidates, whichever of
// them verification keeps. With a 2.5 s window B, 14_14's boundary near 2596 fails its
// verification while the take goes on; its neighbour before it (2294) must still be refined on
// a right side that ends where that pending region starts. Until 2026-12-18 the stream refined
// it again on the longer side, and ended 1 frame off offline's.
TEST(StreamingRecurrence, ARetractedBoundaryStillBoundsItsNeighboursRightSide) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto [skeleton, motion] = read_shared_take(testing::kSharedTakes[1]);  // 14_14
  StreamParams params;
  params.segmenter.recurrence.after = 300;
  const Segmentation offline = segment_take(compute_features(skeleton, motion), params.segmenter);
  StreamingSegmenter segmenter(skeleton, params);
  const auto events = stream_take(skeleton, motion, segmenter);
  const int frames = motion.frames();
  ASSERT_TRUE(std::any_of(events.begin(), events.end(), [&](const BoundaryEvent& e) {
    return e.type == EventType::retracted && e.emitted_at < frames - 1 && e.frame > 2500 &&
           e.frame < 2700;
  }));
  EXPECT_EQ(boundaries_from_segments(segmenter.segments()), offline.boundaries);
}

// Offline is the stream run to its end: a scale-free detector's stream decides exactly the
// pending regions (score peaks and their windows) that the offline segmenter builds.
class StreamingScoreDetector : public StreamingOnTake {};

INSTANTIATE_TEST_SUITE_P(Detectors, StreamingScoreDetector,
                         ::testing::Values(Method::recurrence, Method::divergence),
                         [](const ::testing::TestParamInfo<Method>& param) {
                           return to_string(param.param);
                         });

TEST_P(StreamingScoreDetector, DecidesTheOfflineCandidates) {
  StreamingSegmenter segmenter(skeleton_, params_);
  std::vector<Interval> decided;
  for (const BoundaryEvent& e : stream_take(skeleton_, motion_, segmenter))
    if (e.type == EventType::refined || e.type == EventType::retracted) decided.push_back(e.pending);
  std::sort(decided.begin(), decided.end(),
            [](const Interval& a, const Interval& b) { return a.start < b.start; });
  // A boundary refined and then retracted by the end-of-take verification counts once.
  decided.erase(std::unique(decided.begin(), decided.end()), decided.end());
  std::vector<Interval> offline;
  for (const Candidate& c : segment_take(compute_features(skeleton_, motion_), params_.segmenter)
                                .angle_candidates)
    offline.push_back(c.window);
  ASSERT_GE(offline.size(), 3u);
  EXPECT_EQ(decided, offline);
}

// A session far longer than the history (a take played sixteen times over, with a 40 s history),
// for each streaming detector: the changes tracked stay within what the history holds, and every
// boundary the events left standing is still in the segmentation at the end, those that left the
// history included.
TEST(Streaming, ALongSessionTracksOnlyTheChangesItsHistoryHoldsAndLosesNoBoundary) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const LoadedTake take = read_shared_take({"13", "13_30"});
  for (const Method method : {Method::recurrence, Method::divergence, Method::paper}) {
    StreamParams params;
    params.segmenter.method = method;
    params.history = 4800;
    StreamingSegmenter segmenter(take.skeleton, params);
    const int loops = 16;
    std::map<int, int> standing;  // id -> frame, as the events say
    int most_held = 0, frame = 0;
    const auto follow = [&](const std::vector<BoundaryEvent>& events) {
      for (const BoundaryEvent& e : events) {
        if (e.type == EventType::refined) standing[e.id] = e.frame;
        if (e.type == EventType::retracted) standing.erase(e.id);
      }
    };
    for (int loop = 0; loop < loops; ++loop) {
      for (int t = 0; t < take.motion.frames(); ++t, ++frame) {
        follow(segmenter.push({take.motion.channels.row(t).data(), frame, frame / kCmuFps}));
        most_held = std::max(most_held, segmenter.changes_held());
      }
    }
    follow(segmenter.finish());
    std::vector<int> expected;
    for (const auto& [id, at] : standing) expected.push_back(at);
    std::sort(expected.begin(), expected.end());
    EXPECT_EQ(boundaries_from_segments(segmenter.segments()), expected) << to_string(method);
    // More boundaries than the history can hold, so that holding them all would fail the bound.
    const int bound = params.history / params.segmenter.coarse.min_segment + 4;
    EXPECT_GT(static_cast<int>(expected.size()), 2 * bound) << to_string(method);
    EXPECT_LE(most_held, bound) << to_string(method);
  }
}

// Events while a stream of feature rows runs, and the refinements the history clipped.
struct RunningEvents {
  std::vector<std::tuple<int, int, int, int, int, int>> events;
  int clipped = 0;
};

RunningEvents run_features(const TakeFeatures& f, const StreamParams& params) {
  StreamingSegmenter segmenter(params);
  RunningEvents run;
  for (int t = 0; t < f.frames(); ++t)
    for (const BoundaryEvent& e :
         segmenter.push_features(f.angles.row(t), f.distances.row(t), t / kCmuFps))
      run.events.emplace_back(static_cast<int>(e.type), e.id, e.frame, e.emitted_at,
                              e.pending.start, e.pending.end);
  run.clipped = segmenter.refinements_clipped();
  return run;
}

// The shortest history a segmenter accepts holds everything its decisions read, and retiring
// what left it changes none: the three takes' features played twice in a row (3 min 15 s, about
// 30 boundaries) with minimum_history's 11 s emit the same events while they run, frame for
// frame, as with a history that holds the whole session, for each detector. (The end-of-take
// verification differs by design: it re-verifies the frames held.)
TEST(Streaming, ASessionWithTheShortestHistoryDecidesAsIfItsHistoryHeldEverything) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  std::vector<TakeFeatures> takes;
  for (const auto& take : testing::kSharedTakes) {
    const LoadedTake loaded = read_shared_take(take);
    takes.push_back(compute_features(loaded.skeleton, loaded.motion));
  }
  const int loops = 2;
  TakeFeatures session;
  session.angles.resize(0, kFeatureDims);
  session.distances.resize(0, kFeatureDims);
  for (int loop = 0; loop < loops; ++loop)
    for (const TakeFeatures& f : takes) {
      const Eigen::Index at = session.frames();
      session.angles.conservativeResize(at + f.frames(), Eigen::NoChange);
      session.distances.conservativeResize(at + f.frames(), Eigen::NoChange);
      session.angles.bottomRows(f.frames()) = f.angles;
      session.distances.bottomRows(f.frames()) = f.distances;
    }
  for (const Method method : {Method::recurrence, Method::divergence, Method::paper}) {
    StreamParams shortest;
    shortest.segmenter.method = method;
    shortest.history = minimum_history(shortest);
    ASSERT_GT(session.frames(), 12 * shortest.history);  // most decisions long left the history
    const RunningEvents retiring = run_features(session, shortest);
    EXPECT_GT(retiring.events.size(), 90u) << to_string(method);
    EXPECT_EQ(retiring.clipped, 0) << to_string(method);
    StreamParams whole = shortest;
    whole.history = session.frames();
    EXPECT_EQ(retiring.events, run_features(session, whole).events) << to_string(method);
  }
}

// A boundary refined at L frames of right side (`--min-side`) waits for them: a longer L
// lengthens the shortest history by as much, and 86_01 with L = 7.5 s decides at that minimum as
// with the whole take held.
TEST(Streaming, ALongerMinSideLengthensTheShortestHistory) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const LoadedTake take = read_shared_take(testing::kSharedTakes[2]);
  const TakeFeatures f = compute_features(take.skeleton, take.motion);
  StreamParams params;
  params.min_side = 900;
  const int minimum = minimum_history(params);
  StreamParams longer = params;
  longer.min_side = 1000;
  EXPECT_EQ(minimum_history(longer), minimum + 100);
  params.history = minimum;
  const RunningEvents shortest = run_features(f, params);
  params.history = f.frames();
  const RunningEvents whole = run_features(f, params);
  EXPECT_GT(shortest.events.size(), 10u);
  EXPECT_EQ(shortest.events, whole.events);
  EXPECT_EQ(shortest.clipped, 0);
}

// A change that waits longer than minimum_history allows for the next one to settle is counted:
// after a step, a drift that accelerates for 12 s keeps the divergence score rising, so the
// peak after the step keeps moving, and the step's boundary is revised only once it settles,
// by when the history has dropped frames its neighbourhood holds (a 4 s context makes the step's
// pending region reach past the peak's).
TEST(Streaming, ARefinementOutwaitedByARisingScoreIsCountedAsClipped) {
  const int frames = 4600, step = 1000, drift = 1100, drift_frames = 1500;
  TakeFeatures f;
  f.angles.resize(frames, kFeatureDims);
  for (int t = 0; t < frames; ++t) {
    const int u = std::clamp(t - drift, 0, drift_frames);
    const double level = std::clamp((t - step) / 60.0, 0.0, 1.0) + 1e-6 * u * u;
    const double cycle = t < step ? 0.3 : 0.05;
    const double phase = 2 * std::numbers::pi * t;
    for (int d = 0; d < kFeatureDims; ++d)
      f.angles(t, d) = level * (1 + 0.1 * d) + cycle * std::sin(phase / 7.0 + d) +
                       0.03 * std::sin(phase / 13.0 + 2 * d);
  }
  f.distances = f.angles;
  StreamParams params;
  params.segmenter.method = Method::divergence;
  params.segmenter.refine.context = 480;
  params.history = minimum_history(params);
  const RunningEvents shortest = run_features(f, params);
  params.history = frames;
  const RunningEvents whole = run_features(f, params);
  EXPECT_EQ(whole.clipped, 0);
  EXPECT_GE(shortest.clipped, 1);
  EXPECT_NE(shortest.events, whole.events);  // what the count warns of
}

// A history shorter than refining a boundary models is refused, naming the flag and the
// minimum, for each detector; the minimum grows with what refinement models and is counted in
// frames at the stream's rate.
TEST(Streaming, AHistoryShorterThanARefinementModelsIsRefused) {
  // The defaults' minima, as the README and docs/streaming.md give them.
  const std::map<Method, int> quoted{
      {Method::recurrence, 1360}, {Method::divergence, 1330}, {Method::paper, 1413}};
  for (const Method method : {Method::recurrence, Method::divergence, Method::paper}) {
    StreamParams params;
    params.segmenter.method = method;
    const int minimum = minimum_history(params);
    EXPECT_EQ(minimum, quoted.at(method)) << to_string(method);
    params.history = minimum;
    EXPECT_NO_THROW(StreamingSegmenter{params}) << to_string(method);
    params.history = minimum - 1;
    try {
      StreamingSegmenter refused(params);
      ADD_FAILURE() << to_string(method) << ": a history of " << params.history << " accepted";
    } catch (const std::invalid_argument& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("--history"), std::string::npos) << message;
      EXPECT_NE(message.find("at least " + std::to_string(minimum) + " frames"), std::string::npos)
          << message;
    }
    StreamParams wider = params;
    wider.segmenter.refine.context += 100;
    EXPECT_EQ(minimum_history(wider), minimum + 200) << to_string(method);  // both sides
    const int at_60 = minimum_history(at_frame_rate(params, 60.0));
    EXPECT_NEAR(at_60, minimum / 2, 4) << to_string(method);
  }
}

TEST(Streaming, MethodsWithoutAStreamingFormAreRefused) {
  StreamParams params;
  for (const Method method : {Method::pca, Method::ppca, Method::paper_whole_take}) {
    params.segmenter.method = method;
    EXPECT_THROW(StreamingSegmenter(Skeleton{}, params), std::invalid_argument)
        << to_string(method);
  }
}

// Offline's paper segmenter feeds the stream feature rows: such a segmenter has no skeleton to
// pose frames with, and reports a segmentation only while its history holds the whole take.
TEST(Streaming, AFeatureFedSegmenterRefusesFramesAndATakeLongerThanItsHistory) {
  StreamParams params;
  params.segmenter.method = Method::paper;
  params.history = minimum_history(params);
  const int held_frames = params.history;
  const TakeFeatures f = synthetic(held_frames + 1, [](int t, int) { return t < 700 ? 0.0 : 1.0; },
                                   [](int, int) { return 0.3; });
  StreamingSegmenter fits_history(params), longer_than_history(params);
  const std::vector<double> channels(6, 0.0);
  EXPECT_THROW((void)fits_history.push({channels.data(), 0, 0.0}), std::logic_error);
  for (int t = 0; t < held_frames; ++t) {
    (void)fits_history.push_features(f.angles.row(t), f.distances.row(t), t / 120.0);
    (void)longer_than_history.push_features(f.angles.row(t), f.distances.row(t), t / 120.0);
  }
  EXPECT_THROW((void)fits_history.segmentation(), std::logic_error);  // before finish()
  (void)fits_history.finish();
  const Segmentation held = fits_history.segmentation();
  EXPECT_EQ(held.frames, held_frames);
  EXPECT_EQ(held.angle_ccf.normalised.size(), held_frames);
  EXPECT_EQ(held.regions.confidence.size(), held.regions.pending.size() + 1);
  (void)longer_than_history.push_features(f.angles.row(held_frames), f.distances.row(held_frames),
                                          held_frames / 120.0);
  (void)longer_than_history.finish();
  EXPECT_THROW((void)longer_than_history.segmentation(), std::logic_error);
}

// Offline's whole confidence regions (context 0, the paper's) are unbounded: a stream refuses them.
TEST(Streaming, AnUnboundedRefinementContextIsRefused) {
  StreamParams params;
  params.segmenter.refine.context = 0;
  EXPECT_THROW(StreamingSegmenter(Skeleton{}, params), std::invalid_argument);
}

// The paper's detector re-solves its PPCA every resolve_every frames: 0 would divide by zero.
TEST(Streaming, ThePapersDetectorRefusesAResolveCadenceBelowOneFrame) {
  StreamParams params;
  params.segmenter.method = Method::paper;
  params.segmenter.ccf.resolve_every = 0;
  EXPECT_THROW(StreamingSegmenter(Skeleton{}, params), std::invalid_argument);
  const TakeFeatures f = synthetic(60, [](int t, int) { return t < 30 ? 0.0 : 1.0; },
                                   [](int, int) { return 0.3; });
  EXPECT_THROW((void)segment_take(f, params.segmenter), std::invalid_argument);
}

// Dropping one-set changes is a setting of the whole-take steps' pairing, which the stream does
// not run: refused rather than ignored.
TEST(Streaming, ThePapersStreamRefusesToDropChangesOneFeatureSetSees) {
  StreamParams params;
  params.segmenter.method = Method::paper;
  params.segmenter.regions.keep_unpaired = false;
  EXPECT_THROW(StreamingSegmenter(Skeleton{}, params), std::invalid_argument);
  const TakeFeatures f = synthetic(60, [](int t, int) { return t < 30 ? 0.0 : 1.0; },
                                   [](int, int) { return 0.3; });
  EXPECT_THROW((void)segment_take(f, params.segmenter), std::invalid_argument);
  params.segmenter.method = Method::paper_whole_take;
  EXPECT_NO_THROW((void)segment_take(f, params.segmenter));
}

// Its feature channels refer to its own parameters, which a copy or a move would leave behind.
static_assert(!std::is_copy_constructible_v<StreamingSegmenter> &&
              !std::is_move_constructible_v<StreamingSegmenter> &&
              !std::is_copy_assignable_v<StreamingSegmenter> &&
              !std::is_move_assignable_v<StreamingSegmenter>);

}  // namespace
}  // namespace mocapseg
