// End-to-end: the offline segmenter with default parameters on the three labelled shared takes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <vector>

#include "data_paths.hpp"
#include "mocapseg/evaluation.hpp"
#include "mocapseg/recurrence.hpp"
#include "mocapseg/segmenter.hpp"

namespace mocapseg {
namespace {

using testing::data_path;

struct TakeResult {
  Segmentation segmentation;
  Evaluation evaluation;
  Truth truth;
};

TakeResult run_take(const testing::SharedTake& take) {
  const Skeleton skeleton = read_asf(data_path("cmu/" + take.subject + ".asf"));
  const Motion motion = read_amc(data_path("cmu/" + take.take + ".amc"), skeleton);
  TakeResult result;
  result.segmentation = segment_take(compute_features(skeleton, motion), SegmenterParams{});
  result.truth = read_truth(data_path("truth/" + take.take + ".txt"), motion.frames());
  result.evaluation = evaluate(result.segmentation.segments, result.truth);
  return result;
}

TEST(SegmenterEndToEnd, Take13_30GivesFiveSegmentsWithinOneSecond) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const TakeResult r = run_take(testing::kSharedTakes[0]);
  ASSERT_EQ(r.segmentation.segments.size(), 5u);
  const auto truth = boundaries_from_segments(r.truth.segments);
  ASSERT_EQ(truth.size(), 4u);
  for (std::size_t i = 0; i < truth.size(); ++i)
    EXPECT_LE(std::abs(r.segmentation.boundaries[i] - truth[i]), 120)
        << "boundary " << i << " at " << r.segmentation.boundaries[i] << ", truth " << truth[i];
}

TEST(SegmenterEndToEnd, MeanBoundaryF1AtOneSecondOverSharedTakes) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  double total = 0;
  for (const auto& take : testing::kSharedTakes) {
    const TakeResult r = run_take(take);
    ::testing::Test::RecordProperty(take.take + "_f1_120", std::to_string(r.evaluation.at_120.f1));
    total += r.evaluation.at_120.f1;
  }
  EXPECT_GE(total / 3.0, 0.85);
}

// A take performed the other way round (every left-side feature swapped with its right-side
// counterpart) is the same behaviours: each detector cuts it at the same frames.
TEST(SegmenterEndToEnd, AMirroredTakeIsCutAtTheSameFrames) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto mirror = mirror_permutation();
  for (const auto& take : testing::kSharedTakes) {
    const Skeleton skeleton = read_asf(data_path("cmu/" + take.subject + ".asf"));
    const TakeFeatures features =
        compute_features(skeleton, read_amc(data_path("cmu/" + take.take + ".amc"), skeleton));
    TakeFeatures mirrored = features;
    for (int d = 0; d < kFeatureDims; ++d) {
      mirrored.angles.col(d) = features.angles.col(mirror[d]);
      mirrored.distances.col(d) = features.distances.col(mirror[kFeatureDims + d] - kFeatureDims);
    }
    ASSERT_NE(mirrored.angles, features.angles);
    // Not the paper's stream: it re-solves its PPCA every 0.25 s and keeps each eigenvector's
    // sign from the solve before. Where eigenvalues nearly tie, the columns' order decides the
    // solver's rounding and with it those signs, so a mirrored take can move a boundary (14_14's
    // first by 16 frames, 86_01's by 57).
    for (const Method method : {Method::recurrence, Method::paper_whole_take}) {
      SegmenterParams params;
      params.method = method;
      EXPECT_EQ(segment_take(mirrored, params).boundaries,
                segment_take(features, params).boundaries)
          << take.take << ", " << to_string(method);
    }
  }
}

// 13_30 performed 1.25 times as slowly (every duration the segmenter measures counted at 96 fps,
// as scripts/tempo-check.sh does): its twist turns slowly enough that 0.2 s of it is still one
// moment, and with time alone deciding that, the twist is cut in two.
TEST(SegmenterEndToEnd, ASlowerPerformanceIsCutAtTheHumanBoundaries) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const testing::SharedTake& take = testing::kSharedTakes[0];
  const Skeleton skeleton = read_asf(data_path("cmu/" + take.subject + ".asf"));
  const Motion motion = read_amc(data_path("cmu/" + take.take + ".amc"), skeleton);
  const TakeFeatures features = compute_features(skeleton, motion);
  const Truth truth = read_truth(data_path("truth/" + take.take + ".txt"), motion.frames());
  const auto at_60 = [&](const SegmenterParams& params) {
    return evaluate(segment_take(features, at_frame_rate(params, 96)).segments, truth).at_60;
  };
  const BoundaryScore slower = at_60(SegmenterParams{});
  EXPECT_EQ(slower.detected, slower.truth);
  EXPECT_DOUBLE_EQ(slower.f1, 1.0);
  SegmenterParams time_alone;
  time_alone.recurrence.path_exclusion = 0;
  EXPECT_GT(at_60(time_alone).detected, slower.truth) << "the test must need the path exclusion";
}

// The reason for the path exclusion's default (recurrence.hpp): it is about the slowest tenth
// of the labelled takes' motion per 0.2 s, measured as the detector measures its path (poses of
// both feature sets every `step` frames, distances from sample to sample). Prints the figures
// docs/accuracy.md quotes.
TEST(SegmenterEndToEnd, ThePathExclusionIsAmongTheSlowestMomentsOfTheLabelledTakes) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const RecurrenceParams params;
  const int samples_per_exclusion = params.exclusion / params.step;
  for (const auto& take : testing::kSharedTakes) {
    const Skeleton skeleton = read_asf(data_path("cmu/" + take.subject + ".asf"));
    const TakeFeatures f =
        compute_features(skeleton, read_amc(data_path("cmu/" + take.take + ".amc"), skeleton));
    std::vector<double> step_lengths;
    for (int t = params.step; t < f.frames(); t += params.step) {
      PoseRow change;
      change << f.angles.row(t) - f.angles.row(t - params.step),
          f.distances.row(t) - f.distances.row(t - params.step);
      step_lengths.push_back(change.norm());
    }
    std::vector<double> per_exclusion;
    for (std::size_t i = samples_per_exclusion; i <= step_lengths.size(); ++i)
      per_exclusion.push_back(std::accumulate(step_lengths.begin() + static_cast<long>(i) - samples_per_exclusion,
                                              step_lengths.begin() + static_cast<long>(i), 0.0));
    std::sort(per_exclusion.begin(), per_exclusion.end());
    const auto percentile = [&](double q) {
      return per_exclusion[static_cast<std::size_t>(q * static_cast<double>(per_exclusion.size() - 1))];
    };
    std::printf("%s: path per 0.2 s, percentiles 5 / 10 / 25 / 50: %.2f / %.2f / %.2f / %.2f\n",
                take.take.c_str(), percentile(0.05), percentile(0.10), percentile(0.25),
                percentile(0.50));
    EXPECT_GE(params.path_exclusion, percentile(0.05)) << take.take;
    EXPECT_LE(params.path_exclusion, percentile(0.25)) << take.take;
  }
}

TEST(SegmenterEndToEnd, OutputCoversEveryFrameAndIsDeterministic) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const TakeResult first = run_take(testing::kSharedTakes[2]);
  const TakeResult second = run_take(testing::kSharedTakes[2]);
  EXPECT_EQ(first.segmentation.boundaries, second.segmentation.boundaries);
  int next = 0;
  for (const Interval& s : first.segmentation.segments) {
    EXPECT_EQ(s.start, next);
    next = s.end + 1;
  }
  EXPECT_EQ(next, first.segmentation.frames);
}

}  // namespace
}  // namespace mocapseg
