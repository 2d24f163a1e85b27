// Truth readers (both formats, tiny files and the real CMU ones) and every evaluation metric.
#include "mocapseg/evaluation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#ifndef MOCAPSEG_DATA_DIR
#define MOCAPSEG_DATA_DIR "../shared/data"
#endif

namespace mocapseg {
namespace {

namespace fs = std::filesystem;

// Each test writes its files to its own directory, removed afterwards.
class TruthFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const std::string unique = "_" + std::to_string(std::random_device{}());
    dir_ = fs::temp_directory_path() / ("mocapseg_eval_" + std::string(info->name()) + unique);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  /// Writes `content` byte for byte (binary: the line ends are part of what is tested).
  std::string write(const std::string& name, const std::string& content) {
    const fs::path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << content;
    return path.string();
  }
  fs::path dir_;
};

std::string truth_file(const std::string& name) {
  return std::string(MOCAPSEG_DATA_DIR) + "/truth/" + name;
}

#define SKIP_WITHOUT_DATA(file)                                                       \
  if (!fs::exists(file)) GTEST_SKIP() << "shared data not found: " << (file)

std::vector<Interval> segs(std::initializer_list<Interval> list) { return list; }

// ---------------------------------------------------------------- format A

TEST_F(TruthFileTest, FormatAWithLfAndOwnLength) {
  // Entries 1-2 label 1, 3-5 label 2, 6 label 3: boundaries after entries 2 and 5 -> 24, 60.
  const Truth truth = read_truth(write("a.txt", "1 1 2 2 2 3 \n"), 0);
  EXPECT_EQ(truth.frames, 72);
  EXPECT_EQ(truth.segments, segs({{0, 23}, {24, 59}, {60, 71}}));
  EXPECT_EQ(truth.labels, (std::vector<std::string>{"1", "2", "3"}));
  EXPECT_TRUE(truth.transitions.empty());
}

TEST_F(TruthFileTest, FormatAWithCrlfClipsLastSegmentToFrames) {
  const std::string path = write("a.txt", "1 1 2 2 2 3 \r\n");
  // 61 frames need floor(61 / 12) + 1 = 6 entries: the last one covers frame 60 only.
  Truth truth = read_truth(path, 61);
  EXPECT_EQ(truth.frames, 61);
  EXPECT_EQ(truth.segments, segs({{0, 23}, {24, 59}, {60, 60}}));
  // With 60 frames the sixth entry starts past the end: its label and boundary disappear.
  truth = read_truth(path, 60);
  EXPECT_EQ(truth.segments, segs({{0, 23}, {24, 59}}));
  EXPECT_EQ(truth.labels, (std::vector<std::string>{"1", "2"}));
  // A longer take extends the last label.
  truth = read_truth(path, 100);
  EXPECT_EQ(truth.segments.back(), (Interval{60, 99}));
}

TEST_F(TruthFileTest, FormatAWithoutLineEndAndSingleLabel) {
  const Truth truth = read_truth(write("a.txt", "4 4 4"), 30);
  EXPECT_EQ(truth.segments, segs({{0, 29}}));
  EXPECT_EQ(truth.labels, (std::vector<std::string>{"4"}));
}

TEST_F(TruthFileTest, FormatAOfTwoLabelsIsNotMistakenForAHeader) {
  const Truth truth = read_truth(write("a.txt", "86 1\r\n"), 0);
  EXPECT_EQ(truth.segments, segs({{0, 11}, {12, 23}}));
  EXPECT_EQ(truth.labels, (std::vector<std::string>{"86", "1"}));
}

// ---------------------------------------------------------------- format B

const char* const kTinyB = "7 02\nwalk 10 20 30\nrun 40 50 60\nstop 80 80 80\n";

void expect_tiny_b(const Truth& truth) {
  EXPECT_EQ(truth.frames, 80);
  // 1-based "ends at b" -> 0-based boundary b; window [a, c] -> [a - 1, c - 1].
  EXPECT_EQ(truth.segments, segs({{0, 19}, {20, 49}, {50, 79}}));
  EXPECT_EQ(truth.labels, (std::vector<std::string>{"walk", "run", "stop"}));
  EXPECT_EQ(truth.transitions, segs({{9, 29}, {39, 59}}));
}

TEST_F(TruthFileTest, FormatBWithLf) { expect_tiny_b(read_truth(write("b.txt", kTinyB), 0)); }

TEST_F(TruthFileTest, FormatBWithCrlfAndMatchingFrames) {
  std::string crlf;
  for (char c : std::string(kTinyB)) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  expect_tiny_b(read_truth(write("b.txt", crlf), 80));
}

TEST_F(TruthFileTest, FormatBClipsAndExtendsToFrames) {
  const std::string path = write("b.txt", kTinyB);
  Truth truth = read_truth(path, 90);
  EXPECT_EQ(truth.segments, segs({{0, 19}, {20, 49}, {50, 89}}));
  EXPECT_EQ(truth.transitions, segs({{9, 29}, {39, 59}}));
  // Clipped inside the second window: the window is cut at the last frame.
  truth = read_truth(path, 55);
  EXPECT_EQ(truth.segments, segs({{0, 19}, {20, 49}, {50, 54}}));
  EXPECT_EQ(truth.transitions, segs({{9, 29}, {39, 54}}));
  // Clipped before the second boundary: the third segment and its window are gone.
  truth = read_truth(path, 45);
  EXPECT_EQ(truth.segments, segs({{0, 19}, {20, 44}}));
  EXPECT_EQ(truth.labels, (std::vector<std::string>{"walk", "run"}));
  EXPECT_EQ(truth.transitions, segs({{9, 29}}));
}

// ---------------------------------------------------------------- malformed files

/// Expects read_truth to throw std::runtime_error whose message starts with `path:line:` and
/// holds `fragment`.
void expect_error_at(const std::string& path, int line, const std::string& fragment = "") {
  try {
    (void)read_truth(path, 0);
    ADD_FAILURE() << path << " was accepted";
  } catch (const std::runtime_error& error) {
    const std::string what = error.what();
    const std::string prefix = path + ":" + std::to_string(line) + ":";
    EXPECT_EQ(what.rfind(prefix, 0), 0u)
        << "message '" << what << "' should start with '" << prefix << "'";
    EXPECT_NE(what.find(fragment), std::string::npos)
        << "message '" << what << "' lacks '" << fragment << "'";
  }
}

TEST_F(TruthFileTest, MalformedFilesNamePathAndLine) {
  expect_error_at(write("empty.txt", ""), 1);
  expect_error_at(write("blank.txt", "\r\n  \r\n"), 2);
  expect_error_at(write("word.txt", "1 1 x 2\n"), 1);
  expect_error_at(write("float.txt", "1 1.5 2\r\n"), 1);
  expect_error_at(write("two_lines.txt", "1 1 2\n3 3\n"), 2);
  expect_error_at(write("b_order.txt", "86 01\nwalk 5 10 15\nrun 6 8 9\nstop 20 20 20\n"), 3);
  expect_error_at(write("b_same.txt", "86 01\nwalk 5 10 15\nrun 8 10 12\nstop 20 20 20\n"), 3);
  expect_error_at(write("b_abc.txt", "86 01\r\nwalk 12 10 15\r\nstop 20 20 20\r\n"), 2);
  expect_error_at(write("b_bc.txt", "86 01\nwalk 5 10 9\nstop 20 20 20\n"), 2);
  expect_error_at(write("b_count.txt", "86 01\nwalk 5 10 15\nrun 20 30\nstop 40 40 40\n"), 3);
  expect_error_at(write("b_int.txt", "86 01\nwalk 5 10 15\nrun 20 x 40\nstop 50 50 50\n"), 3);
  expect_error_at(write("b_zero.txt", "86 01\nwalk 0 10 15\nstop 50 50 50\n"), 2);
  expect_error_at(write("b_last.txt", "86 01\nwalk 5 10 15\n\nstop 40 50 60\n"), 4);
  expect_error_at((dir_ / "missing.txt").string(), 0);
}

// Regression: format B was told by its first segment line, so a file of only its header (`86 01`)
// was read as format A, labels 86 and 1. The header is now known by its two-digit trial.
TEST_F(TruthFileTest, AFormatBHeaderWithoutSegmentsIsAnError) {
  expect_error_at(write("header.txt", "86 01\n"), 1, "the file has no segments");
  expect_error_at(write("header_crlf.txt", "\r\n86 01\r\n\r\n"), 2, "no segments");
  // A one-digit trial is still a header when a segment line follows it.
  const Truth truth = read_truth(write("b.txt", "7 2\nwalk 10 20 30\nstop 40 40 40\n"), 0);
  EXPECT_EQ(truth.segments, segs({{0, 19}, {20, 39}}));
}

// Regression: format A took any integer as a label id, `-2` and `0` among them.
TEST_F(TruthFileTest, FormatALabelIdsArePositive) {
  expect_error_at(write("negative.txt", "1 1 -2 2\n"), 1,
                  "expected a positive integer label id for entry 3, got '-2'");
  expect_error_at(write("zero.txt", "0 1 1\n"), 1, "for entry 1, got '0'");
}

// Regression: a truth file that is not text was read whole (/dev/zero without end); a NUL byte now
// stops the reader at its line, and that line is kept in the message.
TEST_F(TruthFileTest, AFileThatIsNotTextIsRefusedAtItsLine) {
  expect_error_at(write("nul.txt", std::string("1 1 2\n2 \0 3\n", 12)), 2,
                  "expected text, got a NUL byte at column 3");
  if (fs::exists("/dev/zero")) expect_error_at("/dev/zero", 1, "NUL byte");
}

TEST_F(TruthFileTest, NegativeFramesAreRejected) {
  EXPECT_THROW((void)read_truth(write("a.txt", "1 2\n"), -1), std::invalid_argument);
}

// ---------------------------------------------------------------- real CMU files

TEST(RealTruth, Subject13Trial30) {
  const std::string path = truth_file("13_30.txt");
  SKIP_WITHOUT_DATA(path);
  // 206 entries; labels change after entries 18 (1 -> 6), 67 (6 -> 4), 118 (4 -> 3) and
  // 161 (3 -> 2), so the 0-based boundaries are 12 t = 216, 804, 1416, 1932.
  const Truth truth = read_truth(path, 2465);
  EXPECT_EQ(truth.frames, 2465);
  EXPECT_EQ(truth.segments,
            segs({{0, 215}, {216, 803}, {804, 1415}, {1416, 1931}, {1932, 2464}}));
  EXPECT_EQ(truth.labels, (std::vector<std::string>{"1", "6", "4", "3", "2"}));
  EXPECT_TRUE(truth.transitions.empty());
  EXPECT_EQ(read_truth(path, 0).frames, 12 * 206);
}

TEST(RealTruth, Subject14Trial14) {
  const std::string path = truth_file("14_14.txt");
  SKIP_WITHOUT_DATA(path);
  // 388 entries = floor(4653 / 12) + 1; changes after entries 38, 87, 134, 190, 298.
  const Truth truth = read_truth(path, 4653);
  EXPECT_EQ(boundaries_from_segments(truth.segments),
            (std::vector<int>{456, 1044, 1608, 2280, 3576}));
  EXPECT_EQ(truth.labels, (std::vector<std::string>{"1", "2", "3", "4", "5", "6"}));
  EXPECT_EQ(truth.segments.back().end, 4652);
}

TEST(RealTruth, Subject86Trial01) {
  const std::string path = truth_file("86_01.txt");
  SKIP_WITHOUT_DATA(path);
  for (int frames : {0, 4579}) {
    const Truth truth = read_truth(path, frames);
    EXPECT_EQ(truth.frames, 4579);
    ASSERT_EQ(truth.segments.size(), 7u);
    EXPECT_EQ(boundaries_from_segments(truth.segments),
              (std::vector<int>{550, 1150, 1980, 2500, 3200, 4065}));
    EXPECT_EQ(truth.segments.back(), (Interval{4065, 4578}));
    EXPECT_EQ(truth.labels, (std::vector<std::string>{"walk", "jump", "walk", "punch", "walk",
                                                      "leg_kick", "punch"}));
    EXPECT_EQ(truth.transitions, segs({{499, 599}, {1099, 1199}, {1929, 2029}, {2449, 2549},
                                       {3149, 3249}, {4014, 4114}}));
  }
}

TEST(RealTruth, Subject86PerfectAndShiftedDetections) {
  const std::string path = truth_file("86_01.txt");
  SKIP_WITHOUT_DATA(path);
  const Truth truth = read_truth(path, 0);
  const Evaluation perfect = evaluate(truth.segments, truth);
  EXPECT_DOUBLE_EQ(perfect.at_60.f1, 1.0);
  EXPECT_DOUBLE_EQ(perfect.coverage_tolerant, 1.0);
  // 560 is 10 off 550, 2100 is 120 off 1980 (inside +-120 only), 2500 and 4065 are missed.
  const auto detected = segments_from_boundaries({560, 1150, 2100, 3200}, 4579);
  const Evaluation shifted = evaluate(detected, truth);
  EXPECT_EQ(shifted.at_60.matched, 3);
  EXPECT_DOUBLE_EQ(shifted.at_60.precision, 0.75);
  EXPECT_DOUBLE_EQ(shifted.at_60.recall, 0.5);
  EXPECT_DOUBLE_EQ(shifted.at_60.f1, 0.6);
  EXPECT_EQ(shifted.at_120.matched, 4);
  EXPECT_DOUBLE_EQ(shifted.at_120.f1, 0.8);
}

// ---------------------------------------------------------------- boundary scores

TEST(ScoreBoundaries, ToleranceIsInclusive) {
  EXPECT_EQ(score_boundaries({160}, {100}, 60).matched, 1);
  EXPECT_EQ(score_boundaries({40}, {100}, 60).matched, 1);
  EXPECT_EQ(score_boundaries({161}, {100}, 60).matched, 0);
  EXPECT_EQ(score_boundaries({39}, {100}, 60).matched, 0);
  EXPECT_EQ(score_boundaries({100}, {100}, 0).matched, 1);
}

TEST(ScoreBoundaries, MeanOffsetIsOverTheMatchedPairsOnly) {
  const BoundaryScore score = score_boundaries({160, 495, 900}, {100, 510, 2000}, 60);
  EXPECT_EQ(score.matched, 2);
  EXPECT_DOUBLE_EQ(score.mean_offset, (60 + 15) / 2.0);  // 900 and 2000 are unmatched
  EXPECT_DOUBLE_EQ(score_boundaries({900}, {100}, 60).mean_offset, 0.0);
}

TEST(ScoreBoundaries, OneDetectionNearTwoTruthsMatchesOnce) {
  const BoundaryScore score = score_boundaries({100}, {90, 110}, 20);
  EXPECT_EQ(score.matched, 1);
  EXPECT_EQ(score.detected, 1);
  EXPECT_EQ(score.truth, 2);
  EXPECT_DOUBLE_EQ(score.precision, 1.0);
  EXPECT_DOUBLE_EQ(score.recall, 0.5);
  EXPECT_DOUBLE_EQ(score.f1, 2.0 / 3.0);
}

TEST(ScoreBoundaries, FindsTheMaximumWhereNearestNeighbourFails) {
  // 108 is nearest to 115, which would leave 120 without a partner; the optimum pairs
  // 108-100 and 120-115.
  const BoundaryScore score = score_boundaries({120, 108}, {115, 100}, 10);
  EXPECT_EQ(score.matched, 2);
  EXPECT_DOUBLE_EQ(score.f1, 1.0);
}

TEST(ScoreBoundaries, DuplicatesMatchOnceEach) {
  BoundaryScore score = score_boundaries({100, 100, 100}, {100}, 5);
  EXPECT_EQ(score.matched, 1);
  EXPECT_DOUBLE_EQ(score.precision, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(score.recall, 1.0);
  score = score_boundaries({100}, {100, 100}, 5);
  EXPECT_EQ(score.matched, 1);
  EXPECT_DOUBLE_EQ(score.recall, 0.5);
  EXPECT_EQ(score_boundaries({100, 100}, {98, 103}, 5).matched, 2);
}

TEST(ScoreBoundaries, EmptySets) {
  BoundaryScore score = score_boundaries({}, {}, 60);
  EXPECT_DOUBLE_EQ(score.precision, 1.0);
  EXPECT_DOUBLE_EQ(score.recall, 1.0);
  EXPECT_DOUBLE_EQ(score.f1, 1.0);
  score = score_boundaries({}, {100}, 60);  // nothing found: nothing wrong, everything missed
  EXPECT_DOUBLE_EQ(score.precision, 1.0);
  EXPECT_DOUBLE_EQ(score.recall, 0.0);
  EXPECT_DOUBLE_EQ(score.f1, 0.0);
  score = score_boundaries({100}, {}, 60);  // nothing to find: all found, all detections wrong
  EXPECT_DOUBLE_EQ(score.precision, 0.0);
  EXPECT_DOUBLE_EQ(score.recall, 1.0);
  EXPECT_DOUBLE_EQ(score.f1, 0.0);
  EXPECT_EQ(score.tolerance, 60);
}

TEST(ScoreBoundaries, NegativeToleranceIsRejected) {
  EXPECT_THROW((void)score_boundaries({1}, {1}, -1), std::invalid_argument);
}

/// Maximum bipartite matching by augmenting paths (Kuhn): slow but obviously optimal.
int brute_force_matches(const std::vector<int>& detected, const std::vector<int>& truth,
                        int tolerance) {
  std::vector<int> owner(truth.size(), -1);
  int matched = 0;
  for (std::size_t d = 0; d < detected.size(); ++d) {
    std::vector<bool> seen(truth.size(), false);
    std::function<bool(std::size_t)> augment = [&](std::size_t i) {
      for (std::size_t t = 0; t < truth.size(); ++t) {
        if (seen[t] || std::abs(detected[i] - truth[t]) > tolerance) continue;
        seen[t] = true;
        if (owner[t] < 0 || augment(static_cast<std::size_t>(owner[t]))) {
          owner[t] = static_cast<int>(i);
          return true;
        }
      }
      return false;
    };
    if (augment(d)) ++matched;
  }
  return matched;
}

TEST(ScoreBoundaries, GreedyEqualsMaximumMatchingOnRandomCases) {
  std::mt19937 rng(20240601);
  std::uniform_int_distribution<int> count(0, 8), frame(0, 100), tol(0, 15);
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<int> detected(static_cast<std::size_t>(count(rng)));
    std::vector<int> truth(static_cast<std::size_t>(count(rng)));
    for (int& f : detected) f = frame(rng);
    for (int& f : truth) f = frame(rng);
    const int tolerance = tol(rng);
    ASSERT_EQ(score_boundaries(detected, truth, tolerance).matched,
              brute_force_matches(detected, truth, tolerance))
        << "trial " << trial;
  }
}

// ---------------------------------------------------------------- evaluate

Truth make_truth(std::vector<Interval> segments, std::vector<Interval> transitions = {}) {
  Truth truth;
  truth.frames = segments.back().end + 1;
  truth.labels.assign(segments.size(), "x");
  truth.segments = std::move(segments);
  truth.transitions = std::move(transitions);
  return truth;
}

TEST(Evaluate, ErrorRateOnHandComputedExample) {
  const Truth truth = make_truth({{0, 39}, {40, 99}});
  const Evaluation result = evaluate(segs({{0, 29}, {30, 69}, {70, 99}}), truth);
  ASSERT_EQ(result.segment_errors.size(), 2u);
  // Truth 0 overlaps detected 0 by 30 and detected 1 by 10 -> detected 0:
  // N_mis = 0, N_reddn = 40 - 30 = 10, ER = 10 / 40.
  const SegmentError& first = result.segment_errors[0];
  EXPECT_EQ(first.truth_index, 0);
  EXPECT_EQ(first.matched_index, 0);
  EXPECT_EQ(first.missed, 0);
  EXPECT_EQ(first.redundant, 10);
  EXPECT_DOUBLE_EQ(first.error_rate, 0.25);
  // Truth 1 overlaps detected 1 and 2 by 30 each -> the earlier, detected 1 = [30, 69]:
  // N_mis = frames 30..39 = 10, N_reddn = 60 - 30 = 30, ER = 40 / 60.
  const SegmentError& second = result.segment_errors[1];
  EXPECT_EQ(second.truth_index, 1);
  EXPECT_EQ(second.matched_index, 1);
  EXPECT_EQ(second.missed, 10);
  EXPECT_EQ(second.redundant, 30);
  EXPECT_DOUBLE_EQ(second.error_rate, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(result.max_error_rate, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(result.mean_error_rate, (0.25 + 2.0 / 3.0) / 2);
  // One-to-one: truth 0 <- detected 0 (30 frames), truth 1 <- detected 1 (30 frames).
  EXPECT_DOUBLE_EQ(result.frame_accuracy, 0.6);
  // Coverage: detected 0 -> truth 0 (30), 1 -> truth 1 (30 > 10), 2 -> truth 1 (30).
  EXPECT_DOUBLE_EQ(result.coverage_strict, 0.9);
  EXPECT_DOUBLE_EQ(result.coverage_tolerant, 0.9);  // no windows
  // Boundaries 30, 70 against 40: one match at +-60 and +-120.
  EXPECT_EQ(result.at_60.matched, 1);
  EXPECT_DOUBLE_EQ(result.at_60.precision, 0.5);
  EXPECT_DOUBLE_EQ(result.at_60.recall, 1.0);
  EXPECT_EQ(result.at_120.tolerance, 120);
  EXPECT_EQ(result.at_120.matched, 1);
}

TEST(Evaluate, OneDetectionBestForTwoTruthsCountsOnceInFrameAccuracy) {
  const Truth truth = make_truth({{0, 9}, {10, 99}});
  const Evaluation result = evaluate(segs({{0, 99}}), truth);
  // Both truth segments pick the single detected segment; ER can exceed 1 (90 missed / 10).
  EXPECT_EQ(result.segment_errors[0].matched_index, 0);
  EXPECT_EQ(result.segment_errors[0].missed, 90);
  EXPECT_DOUBLE_EQ(result.segment_errors[0].error_rate, 9.0);
  EXPECT_EQ(result.segment_errors[1].missed, 10);
  EXPECT_DOUBLE_EQ(result.segment_errors[1].error_rate, 10.0 / 90.0);
  // It counts for truth 1 (90 frames overlap), not for truth 0 as well.
  EXPECT_DOUBLE_EQ(result.frame_accuracy, 0.9);
  EXPECT_DOUBLE_EQ(result.coverage_strict, 0.9);
  EXPECT_DOUBLE_EQ(result.at_60.precision, 1.0);  // nothing detected
  EXPECT_DOUBLE_EQ(result.at_60.recall, 0.0);
}

TEST(Evaluate, PerfectSegmentationScoresOneAndZero) {
  const Truth truth = make_truth({{0, 99}, {100, 249}, {250, 299}}, {{90, 110}, {240, 260}});
  const Evaluation result = evaluate(truth.segments, truth);
  EXPECT_DOUBLE_EQ(result.at_60.f1, 1.0);
  EXPECT_DOUBLE_EQ(result.at_120.f1, 1.0);
  EXPECT_DOUBLE_EQ(result.max_error_rate, 0.0);
  EXPECT_DOUBLE_EQ(result.mean_error_rate, 0.0);
  EXPECT_DOUBLE_EQ(result.frame_accuracy, 1.0);
  EXPECT_DOUBLE_EQ(result.coverage_strict, 1.0);
  EXPECT_DOUBLE_EQ(result.coverage_tolerant, 1.0);
  for (const SegmentError& error : result.segment_errors) {
    EXPECT_EQ(error.matched_index, error.truth_index);
  }
}

TEST(Evaluate, OverSegmentationKeepsCoverageButLosesF1) {
  const Truth truth = make_truth({{0, 99}, {100, 199}});
  // Each behaviour cut into four pieces of 25 frames: boundaries 25, 50, ..., 175.
  const auto detected = segments_from_boundaries({25, 50, 75, 100, 125, 150, 175}, 200);
  const Evaluation result = evaluate(detected, truth);
  EXPECT_DOUBLE_EQ(result.coverage_strict, 1.0);
  EXPECT_DOUBLE_EQ(result.coverage_tolerant, 1.0);
  EXPECT_EQ(result.at_60.matched, 1);
  EXPECT_DOUBLE_EQ(result.at_60.precision, 1.0 / 7.0);
  EXPECT_DOUBLE_EQ(result.at_60.recall, 1.0);
  EXPECT_DOUBLE_EQ(result.at_60.f1, 0.25);
  // Each truth segment keeps one 25-frame piece (the earliest of four equal overlaps).
  EXPECT_EQ(result.segment_errors[1].matched_index, 4);
  EXPECT_DOUBLE_EQ(result.max_error_rate, 0.75);
  EXPECT_DOUBLE_EQ(result.frame_accuracy, 0.25);
}

TEST(Evaluate, TolerantCoverageLeavesTransitionWindowsOut) {
  const Truth truth = make_truth({{0, 49}, {50, 99}}, {{40, 59}});
  const Evaluation result = evaluate(segs({{0, 59}, {60, 99}}), truth);
  // The 10 wrong frames 50..59 all lie in the window.
  EXPECT_DOUBLE_EQ(result.coverage_strict, 0.9);
  EXPECT_DOUBLE_EQ(result.coverage_tolerant, 1.0);
  // Overlapping windows are not counted twice: 70 frames outside [40, 59] u [45, 69].
  const Truth overlapping = make_truth({{0, 49}, {50, 99}}, {{40, 59}, {45, 69}});
  const Evaluation late = evaluate(segs({{0, 64}, {65, 99}}), overlapping);
  EXPECT_DOUBLE_EQ(late.coverage_strict, 0.85);
  EXPECT_DOUBLE_EQ(late.coverage_tolerant, 1.0);
  // Every frame in a window: nothing left to score.
  const Truth all_window = make_truth({{0, 9}, {10, 19}}, {{0, 19}});
  EXPECT_DOUBLE_EQ(evaluate(segs({{0, 19}}), all_window).coverage_tolerant, 1.0);
}

TEST(Evaluate, RejectsDetectionsThatDoNotCoverTheTake) {
  const Truth truth = make_truth({{0, 49}, {50, 99}});
  EXPECT_THROW((void)evaluate({}, truth), std::invalid_argument);
  EXPECT_THROW((void)evaluate(segs({{1, 99}}), truth), std::invalid_argument);
  EXPECT_THROW((void)evaluate(segs({{0, 98}}), truth), std::invalid_argument);
  EXPECT_THROW((void)evaluate(segs({{0, 100}}), truth), std::invalid_argument);
  EXPECT_THROW((void)evaluate(segs({{0, 40}, {42, 99}}), truth), std::invalid_argument);
  EXPECT_THROW((void)evaluate(segs({{0, 40}, {40, 99}}), truth), std::invalid_argument);
  EXPECT_THROW((void)evaluate(segs({{50, 99}, {0, 49}}), truth), std::invalid_argument);
  EXPECT_THROW((void)evaluate(segs({{0, 49}, {50, 49}, {50, 99}}), truth), std::invalid_argument);
  EXPECT_THROW((void)evaluate(segs({{0, 99}}), Truth{}), std::invalid_argument);
}

TEST(SegmentsAt120Fps, KeepEachBoundarysTimeInTheTruthsFrames) {
  const std::vector<Interval> at_60{{0, 99}, {100, 199}, {200, 249}};
  EXPECT_EQ(segments_at_120_fps(at_60, 250, 60),
            (std::vector<Interval>{{0, 199}, {200, 399}, {400, 499}}));
  EXPECT_EQ(segments_at_120_fps(at_60, 250, 120), at_60);
  EXPECT_EQ(frame_at_120_fps(41, 100), 49);  // 0.41 s: 49.2 frames at 120 fps
  EXPECT_THROW((void)segments_at_120_fps(at_60, 250, 0), std::invalid_argument);
  // A tiny rate puts the take's frames beyond an int at 120 fps.
  EXPECT_THROW((void)segments_at_120_fps(at_60, 250, 1e-8), std::invalid_argument);
}

TEST(TruthAtRate, PutsEachSegmentAtItsTimeInTheTakesFrames) {
  Truth truth;
  truth.segments = {{0, 199}, {200, 200}, {201, 499}};  // 120-fps frames
  truth.labels = {"walk", "blink", "jump"};
  truth.transitions = {{180, 220}};
  truth.frames = 500;
  const Truth at_30 = truth_at_rate(truth, 125, 30);
  EXPECT_EQ(at_30.segments, (std::vector<Interval>{{0, 49}, {50, 124}}));  // 1 frame: < 1 at 30
  EXPECT_EQ(at_30.labels, (std::vector<std::string>{"walk", "jump"}));
  EXPECT_EQ(at_30.transitions, (std::vector<Interval>{{45, 55}}));
  EXPECT_EQ(at_30.frames, 125);
  EXPECT_EQ(truth_at_rate(truth, 500, 120).segments, truth.segments);
}

}  // namespace
}  // namespace mocapseg
