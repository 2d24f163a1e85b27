// The mocapseg executable: exit codes, messages and output shape, run as a user would.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "data_paths.hpp"
#include "mocapseg/acclaim.hpp"
#include "mocapseg/evaluation.hpp"
#include "mocapseg/streaming.hpp"

namespace mocapseg {
namespace {

struct CliRun {
  int exit_code;
  std::string output;  // stdout and stderr together
};

CliRun run_cli(const std::string& arguments) {
  const std::string command = std::string(MOCAPSEG_CLI) + " " + arguments + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  CliRun run{-1, ""};
  if (pipe == nullptr) return run;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe) != nullptr) run.output += buffer.data();
  const int status = pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

std::string write_temp(const std::string& name, const std::string& contents) {
  const auto path = std::filesystem::temp_directory_path() / ("mocapseg_cli_" + name);
  std::ofstream(path, std::ios::binary) << contents;
  return path.string();
}

std::string take_args(const std::string& amc) {
  return "--asf " + testing::data_path("cmu/13.asf") + " --amc " + amc;
}

TEST(Cli, SegmentPrintsTheDocumentedJson) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const CliRun run = run_cli("segment " + take_args(testing::data_path("cmu/13_30.amc")) +
                          " --frames 1200 2>/dev/null");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto json = nlohmann::json::parse(run.output);
  EXPECT_EQ(json["take"], "13_30");
  EXPECT_EQ(json["frames"], 1200);
  EXPECT_EQ(json["fps"], 120.0);
  int next = 0;
  for (const auto& s : json["segments"]) {
    EXPECT_EQ(s["start"].get<int>(), next);
    next = s["end"].get<int>() + 1;
  }
  EXPECT_EQ(next, 1200);
  for (const char* key : {"boundaries", "confidence", "pending", "params"})
    EXPECT_TRUE(json.contains(key)) << key;
  EXPECT_EQ(json["params"]["q"], 3);
  EXPECT_EQ(json["params"]["sigma"], 7.0);
  EXPECT_EQ(json["params"]["components"], 3);
}

TEST(Cli, ParametersAreSettableAndRecorded) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const CliRun run = run_cli("segment " + take_args(testing::data_path("cmu/13_30.amc")) +
                          " --frames 600 --tval 20 --q 2 --refine halves 2>/dev/null");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto json = nlohmann::json::parse(run.output);
  EXPECT_EQ(json["params"]["tval"], 20.0);
  EXPECT_EQ(json["params"]["q"], 2);
  EXPECT_EQ(json["params"]["refine"], "halves");
}

TEST(Cli, CsvFormat) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const CliRun run = run_cli("segment " + take_args(testing::data_path("cmu/13_30.amc")) +
                          " --frames 300 --format csv 2>/dev/null");
  ASSERT_EQ(run.exit_code, 0);
  EXPECT_EQ(run.output.rfind("take,segment,start,end,frames\n", 0), 0u) << run.output;
}

TEST(Cli, GarbageAmcFailsWithFileAndLine) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string amc = write_temp("garbage.amc", ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 1 2 x\n");
  const CliRun run = run_cli("segment " + take_args(amc));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.output.find(amc + ":4:"), std::string::npos) << run.output;
}

TEST(Cli, EmptyAndMissingFilesFailCleanly) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string empty = write_temp("empty.amc", "");
  CliRun run = run_cli("segment " + take_args(empty));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.output.find("expected at least one frame"), std::string::npos) << run.output;
  run = run_cli("segment --asf /nonexistent.asf --amc " + empty);
  EXPECT_NE(run.exit_code, 0);
}

TEST(Cli, SegmentAndStreamReadABvhTake) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string bvh = testing::data_path("bvh/131_01.bvh");
  CliRun run = run_cli("segment --bvh " + bvh + " 2>/dev/null");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto offline = nlohmann::json::parse(run.output);
  EXPECT_EQ(offline["take"], "131_01");
  EXPECT_EQ(offline["frames"], 994);
  run = run_cli("stream --bvh " + bvh + " 2>/dev/null | tail -n 1");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto end = nlohmann::json::parse(run.output);
  EXPECT_EQ(end["type"], "end");
  EXPECT_EQ(end["segments"], offline["segments"]);  // the stream ends as offline, as for AMC

  run = run_cli("segment --bvh " + bvh + " --asf " + testing::data_path("cmu/13.asf"));
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.output.find("excludes"), std::string::npos) << run.output;
  run = run_cli("segment --asf " + testing::data_path("cmu/13.asf"));
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.output.find("give a take"), std::string::npos) << run.output;
}

// The flag says what a file is, whatever its name: segment and replay read a take alike.
TEST(Cli, ATakeIsReadByItsFlagNotItsExtension) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto renamed = std::filesystem::temp_directory_path() / "mocapseg_cli_bvh.txt";
  std::filesystem::copy_file(testing::data_path("bvh/131_01.bvh"), renamed,
                             std::filesystem::copy_options::overwrite_existing);
  CliRun run = run_cli("segment --bvh " + renamed.string() + " 2>/dev/null");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto offline = nlohmann::json::parse(run.output);
  run = run_cli("replay --speed max --bvh " + renamed.string() + " 2>/dev/null | tail -n 1");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto replayed = nlohmann::json::parse(run.output);
  EXPECT_EQ(replayed["frames"], offline["frames"]);
  EXPECT_EQ(replayed["segments"], offline["segments"]);
}

TEST(Cli, ABvhTakeIsSegmentedAtItsOwnFrameRate) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string original = testing::data_path("bvh/131_01.bvh");
  std::ifstream in(original, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t at = text.find("Frame Time:");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, text.find('\n', at) - at, "Frame Time: 0.0166667");
  const std::string sixty = write_temp("sixty.bvh", text);
  CliRun run = run_cli("segment --bvh " + sixty + " 2>/dev/null");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto from_file = nlohmann::json::parse(run.output);
  EXPECT_NEAR(from_file["fps"].get<double>(), 60.0, 1e-3);
  // The Frame Time is the rate the parameters are scaled to, as --fps would set it.
  run = run_cli("segment --fps 60 --bvh " + original + " 2>/dev/null");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(nlohmann::json::parse(run.output)["segments"], from_file["segments"]);
  run = run_cli("segment --bvh " + original + " 2>/dev/null");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NEAR(nlohmann::json::parse(run.output)["fps"].get<double>(), 120.0, 1e-3);
  // Replay paces and records the take at its rate.
  const auto folder = std::filesystem::temp_directory_path() / "mocapseg_cli_sixty";
  std::filesystem::remove_all(folder);
  run = run_cli("replay --speed max --quiet --bvh " + sixty + " --out " + folder.string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  std::ifstream sidecar(folder / "mocapseg_cli_sixty.segments.json");
  ASSERT_TRUE(sidecar) << run.output;
  EXPECT_NEAR(nlohmann::json::parse(sidecar)["fps"].get<double>(), 60.0, 1e-3);
}

/// scripts/resample_amc.py: `amc` with every `step`th frame, as a capture at 1/step the rate.
std::string every_nth_frame(const std::string& amc, int step, const std::string& name) {
  const auto out = std::filesystem::temp_directory_path() / ("mocapseg_cli_" + name);
  const std::string resample = "python3 " + std::string(MOCAPSEG_SOURCE_DIR) +
                               "/scripts/resample_amc.py " + amc + " " + out.string() +
                               " --every " + std::to_string(step) + " 2>&1";
  EXPECT_EQ(std::system(resample.c_str()), 0) << resample;
  return out.string();
}

TEST(Cli, ATakeAtHalfTheRateIsCutAtTheSameTimes) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  for (const std::string take : {"13_30", "86_01"}) {
    const std::string asf = testing::data_path("cmu/" + take.substr(0, 2) + ".asf");
    const std::string amc = testing::data_path("cmu/" + take + ".amc");
    CliRun run = run_cli("segment --asf " + asf + " --amc " + amc + " 2>/dev/null");
    ASSERT_EQ(run.exit_code, 0) << run.output;
    const auto full_json = nlohmann::json::parse(run.output);
    const auto full = full_json["boundaries"].get<std::vector<int>>();
    const std::string half_rate = every_nth_frame(amc, 2, take + "_60fps.amc");
    const std::string args = "--fps 60 --asf " + asf + " --amc " + half_rate;
    run = run_cli("segment " + args + " 2>/dev/null");
    ASSERT_EQ(run.exit_code, 0) << run.output;
    const auto half = nlohmann::json::parse(run.output);
    EXPECT_EQ(half["frames"].get<int>(), (full_json["frames"].get<int>() + 1) / 2) << take;
    const auto boundaries = half["boundaries"].get<std::vector<int>>();
    ASSERT_EQ(boundaries.size(), full.size()) << take << ": " << half["boundaries"];
    for (std::size_t i = 0; i < full.size(); ++i)  // within 2 frames at 60 fps (33 ms)
      EXPECT_NEAR(2 * boundaries[i], full[i], 4) << take << " boundary " << i;
    run = run_cli("stream " + args + " 2>/dev/null | tail -n 1");
    ASSERT_EQ(run.exit_code, 0) << run.output;
    const auto end = nlohmann::json::parse(run.output);
    EXPECT_EQ(end["segments"], half["segments"]) << take;  // the stream ends as offline
    EXPECT_EQ(end["fps"], 60.0);
    // eval scores it in the truth's 120-fps frames, and its delays in the take's seconds.
    const std::string truth = testing::data_path("truth/" + take + ".txt");
    const auto scores = [&](const std::string& producer) {
      const CliRun scored = run_cli(producer + " 2>/dev/null | " + std::string(MOCAPSEG_CLI) +
                                    " eval --format json --truth " + truth);
      EXPECT_EQ(scored.exit_code, 0) << scored.output;
      return nlohmann::json::parse(scored.output)["takes"][0];
    };
    const std::string full_args = "--asf " + asf + " --amc " + amc;
    // The same boundaries found, each at the same time to within 2 frames of 120 fps.
    const auto same_boundaries = [&](const nlohmann::json& a, const nlohmann::json& b) {
      for (const char* count : {"matched", "detected", "truth"}) EXPECT_EQ(a[count], b[count]) << take;
      EXPECT_NEAR(a["mean_offset"].get<double>(), b["mean_offset"].get<double>(), 2) << take;
    };
    const auto at_120 = scores("stream " + full_args), at_60 = scores("stream " + args);
    same_boundaries(at_60["at_60"], at_120["at_60"]);
    same_boundaries(at_60["at_120"], at_120["at_120"]);
    EXPECT_NEAR(at_60["max_error_rate"].get<double>(), at_120["max_error_rate"].get<double>(),
                0.02) << take;
    for (const char* type : {"provisional", "refined"}) {
      EXPECT_EQ(at_60["delay"][type]["count"], at_120["delay"][type]["count"]) << take << type;
      EXPECT_NEAR(at_60["delay"][type]["median_s"].get<double>(),
                  at_120["delay"][type]["median_s"].get<double>(), 0.05) << take << " " << type;
    }
    same_boundaries(scores("segment " + args)["at_60"], scores("segment " + full_args)["at_60"]);
    // replay's end line says the rate too, so eval scores it as it scores the stream.
    run = run_cli("replay --speed max " + args + " 2>/dev/null | tail -n 1");
    ASSERT_EQ(run.exit_code, 0) << run.output;
    EXPECT_EQ(nlohmann::json::parse(run.output)["fps"], 60.0) << take;
    EXPECT_EQ(scores("replay --speed max " + args), at_60) << take;
  }
}

TEST(Cli, TakesShorterThanAnyWindowAreOneSegmentOfflineAndStreamed) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string take = take_args(testing::data_path("cmu/13_30.amc"));
  for (const char* method : {"recurrence", "divergence", "paper"}) {
    for (const int frames : {1, 2, 100}) {
      const std::string args = take + " --method " + method + " --frames " + std::to_string(frames);
      const CliRun offline = run_cli("segment " + args + " 2>/dev/null");
      ASSERT_EQ(offline.exit_code, 0) << method << " " << frames << ": " << offline.output;
      const CliRun streamed = run_cli("stream " + args + " 2>/dev/null | tail -n 1");
      ASSERT_EQ(streamed.exit_code, 0) << method << " " << frames << ": " << streamed.output;
      const auto segments = nlohmann::json::parse(offline.output)["segments"];
      ASSERT_EQ(segments.size(), 1u) << method << " " << frames;
      EXPECT_EQ(segments[0]["end"], frames - 1);
      EXPECT_EQ(nlohmann::json::parse(streamed.output)["segments"], segments) << method << " " << frames;
    }
  }
}

// scripts/splice_takes.py (the spliced takes of scripts/splice-eval.sh): each take is whole
// pieces of its source's frames, and its truth ends where the take does.
TEST(Cli, SplicedTakesAreWholePiecesOfTheirSourceWithTruthAtTheSplices) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto out = std::filesystem::temp_directory_path() / "mocapseg_cli_splice";
  std::filesystem::remove_all(out);
  const std::string generate = "python3 " + std::string(MOCAPSEG_SOURCE_DIR) +
                               "/scripts/splice_takes.py " + testing::data_path("") + " " +
                               out.string() + " --per-take 1 --seed 3 2>&1";
  ASSERT_EQ(std::system(generate.c_str()), 0) << generate;
  const Skeleton skeleton = read_asf(testing::data_path("cmu/13.asf"));
  const Motion source = read_amc(testing::data_path("cmu/13_30.amc"), skeleton);
  const Motion spliced = read_amc((out / "splice_13_30_00.amc").string(), skeleton);
  const Truth truth = read_truth((out / "splice_13_30_00.txt").string(), spliced.frames());
  ASSERT_GE(truth.segments.size(), 4u);
  EXPECT_EQ(truth.segments.back().end, spliced.frames() - 1);
  for (const Interval& piece : truth.segments) {
    // The source frame the piece starts at; every later frame of the piece follows it there.
    int from = -1;
    for (int t = 0; t < source.frames() && from < 0; ++t)
      if (source.channels.row(t) == spliced.channels.row(piece.start)) from = t;
    ASSERT_GE(from, 0) << "piece at " << piece.start;
    for (int k = 0; k < piece.length(); ++k)
      ASSERT_EQ(source.channels.row(from + k), spliced.channels.row(piece.start + k))
          << "piece at " << piece.start << ", frame " << k;
  }
  const CliRun run = run_cli("eval --suite " + (out / "suite.txt").string());
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("splice_86_01_00"), std::string::npos) << run.output;
}

// A suite names files, not rates: --fps and --frames apply to each of its takes, as they do to
// the one take of --asf/--amc (until 2026-12-18 `eval --suite` ignored both).
TEST(Cli, EvalSuiteAppliesTheRateAndFrameCountToEachTake) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string amc = testing::data_path("cmu/13_30.amc");
  const std::string truth = testing::data_path("truth/13_30.txt");
  const std::string suite = write_temp(
      "rate_suite.txt", testing::data_path("cmu/13.asf") + " " + amc + " " + truth + "\n");
  const auto row = [](const std::string& arguments) {
    const CliRun run = run_cli("eval " + arguments + " --format json");
    EXPECT_EQ(run.exit_code, 0) << run.output;
    return nlohmann::json::parse(run.output)["takes"][0];
  };
  const std::string limits = " --fps 96 --frames 2000";
  const nlohmann::json one_take = row("--truth " + truth + " " + take_args(amc) + limits);
  EXPECT_EQ(row("--suite " + suite + limits), one_take);
  EXPECT_NE(row("--suite " + suite), one_take);
}

TEST(Cli, TruncatedLastFrameIsReportedAndDropped) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  std::ifstream in(testing::data_path("cmu/13_30.amc"), std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text.resize(text.size() - 40);  // cut inside the last frame
  const CliRun run = run_cli("segment " + take_args(write_temp("cut.amc", text)) + " --format csv");
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("truncated"), std::string::npos) << run.output;
}

TEST(Cli, EvalScoresStdinAgainstTruth) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string segmentation = write_temp(
      "seg.json", R"({"take":"13_30","frames":2465,"segments":[{"start":0,"end":215},)"
                  R"({"start":216,"end":803},{"start":804,"end":1415},{"start":1416,"end":1931},)"
                  R"({"start":1932,"end":2464}]})");
  const CliRun run = run_cli("eval --truth " + testing::data_path("truth/13_30.txt") +
                          " --format json < " + segmentation);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto json = nlohmann::json::parse(run.output);
  EXPECT_DOUBLE_EQ(json["takes"][0]["at_60"]["f1"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(json["takes"][0]["max_error_rate"].get<double>(), 0.0);
}

TEST(Cli, EvalScoresAnEventStreamAndItsDelaysCountingARevisionApart) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  // Two boundaries; the second refined twice (a revision). Delays: provisional 100 and 120
  // frames, refined 300 and 340 (the revision, 400, is counted apart).
  const std::string events = write_temp(
      "events.jsonl",
      R"({"type":"provisional","id":0,"frame":216,"emitted_at":316,"pending":[156,276]})" "\n"
      R"({"type":"refined","id":0,"frame":216,"emitted_at":516,"pending":[156,276]})" "\n"
      R"({"type":"provisional","id":1,"frame":800,"emitted_at":920,"pending":[740,860]})" "\n"
      R"({"type":"refined","id":1,"frame":804,"emitted_at":1144,"pending":[740,860]})" "\n"
      R"({"type":"refined","id":1,"frame":806,"emitted_at":1206,"pending":[740,860]})" "\n"
      R"({"type":"end","frames":2465,"segments":[{"start":0,"end":215},{"start":216,"end":805},)"
      R"({"start":806,"end":2464}]})" "\n");
  const CliRun run = run_cli("eval --truth " + testing::data_path("truth/13_30.txt") +
                             " --format json < " + events);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto take = nlohmann::json::parse(run.output)["takes"][0];
  EXPECT_DOUBLE_EQ(take["at_60"]["recall"].get<double>(), 0.5);  // 2 of the 4 true boundaries
  EXPECT_EQ(take["delay"]["provisional"]["count"], 2);
  EXPECT_EQ(take["delay"]["provisional"]["max_frames"], 120);
  EXPECT_EQ(take["delay"]["provisional"]["revisions"], 0);
  EXPECT_EQ(take["delay"]["refined"]["count"], 2);
  EXPECT_EQ(take["delay"]["refined"]["max_frames"], 340);
  EXPECT_EQ(take["delay"]["refined"]["revisions"], 1);
}

/// compare's table rows as {first column, second column} -> the row's remaining fields.
std::map<std::pair<std::string, std::string>, std::vector<double>> compare_rows(
    const std::string& output) {
  std::map<std::pair<std::string, std::string>, std::vector<double>> rows;
  std::istringstream lines(output);
  std::string line;
  std::getline(lines, line);  // the header
  while (std::getline(lines, line)) {
    std::istringstream fields(line);
    std::string take, method;
    fields >> take >> method;
    std::vector<double>& values = rows[{take, method}];
    for (double v; fields >> v;) values.push_back(v);
  }
  return rows;
}

TEST(Cli, ComparePrintsEveryMethodOnTheTakeAndItsMean) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const CliRun run = run_cli("compare " + take_args(testing::data_path("cmu/13_30.amc")) +
                             " --truth " + testing::data_path("truth/13_30.txt") +
                             " --frames 1500 2>/dev/null");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(run.output.rfind("take", 0), 0u) << run.output;
  const auto rows = compare_rows(run.output);
  EXPECT_EQ(rows.size(), 6u) << run.output;
  for (const char* method : {"paper-whole-take", "pca", "ppca"})
    for (const char* take : {"13_30", "mean"}) {
      const auto row = rows.find({take, method});
      ASSERT_NE(row, rows.end()) << take << " " << method << "\n" << run.output;
      ASSERT_EQ(row->second.size(), 10u) << run.output;  // segs .. ms
      EXPECT_GE(row->second[0], 1) << "segments";
      EXPECT_EQ(row->second[1], 4) << "truth segments in the first 1500 frames";
      for (std::size_t i = 2; i < 9; ++i) EXPECT_GE(row->second[i], 0) << run.output;
    }
}

TEST(Cli, CompareNeedsTruthAndKnownMethods) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  EXPECT_NE(run_cli("compare " + take_args(testing::data_path("cmu/13_30.amc"))).exit_code, 0);
  const CliRun run = run_cli("compare " + take_args(testing::data_path("cmu/13_30.amc")) +
                             " --truth " + testing::data_path("truth/13_30.txt") +
                             " --frames 600 --methods pca,sideways");
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.output.find("sideways"), std::string::npos) << run.output;
}

TEST(Cli, StabilityReportsWhenEachBoundarySettlesAndRecordsItsParameters) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const CliRun run = run_cli("stability " + take_args(testing::data_path("cmu/13_30.amc")) +
                             " --frames 1500 --methods recurrence --step 60 --format json"
                             " 2>/dev/null");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto json = nlohmann::json::parse(run.output);
  EXPECT_EQ(json["step"], 60);
  ASSERT_EQ(json["takes"].size(), 1u);
  const auto& take = json["takes"][0];
  EXPECT_EQ(take["method"], "recurrence");
  EXPECT_EQ(take["params"]["method"], "recurrence");
  ASSERT_GE(take["boundaries"].size(), 2u) << run.output;
  for (const auto& b : take["boundaries"]) {
    EXPECT_GT(b["stable_from"].get<int>(), b["frame"].get<int>());
    EXPECT_LE(b["stable_from"].get<int>(), 1500);
  }
  EXPECT_NE(run_cli("stability --methods paper").exit_code, 0);  // no take given
}

// The paper's steps over the whole take run offline only: the stream commands refuse them and
// name the method that streams them.
TEST(Cli, ThePapersWholeTakeStepsSegmentOfflineAndTheStreamRefusesThem) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string args =
      take_args(testing::data_path("cmu/13_30.amc")) + " --method paper-whole-take";
  const CliRun offline = run_cli("segment " + args + " --frames 1200 2>/dev/null");
  ASSERT_EQ(offline.exit_code, 0) << offline.output;
  EXPECT_EQ(nlohmann::json::parse(offline.output)["params"]["method"], "paper-whole-take");
  for (const char* command : {"stream", "replay --speed max"}) {
    const CliRun streamed = run_cli(std::string(command) + " " + args + " 2>&1");
    EXPECT_NE(streamed.exit_code, 0) << command;
    EXPECT_NE(streamed.output.find("'paper' is its stream"), std::string::npos)
        << command << ": " << streamed.output;
  }
}

// A bad value is refused whole, naming its flag; an address that cannot be used names the flag
// and the address.
TEST(Cli, ReplayRefusesBadSpeedsAndAddressesNamingTheFlag) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string replay =
      "replay --quiet --to 9 " + take_args(testing::data_path("cmu/13_30.amc"));
  const auto expect_refused = [&](const std::string& flags, const std::vector<std::string>& named) {
    const CliRun run = run_cli(replay + " " + flags);
    EXPECT_NE(run.exit_code, 0) << flags << ": " << run.output;
    for (const std::string& text : named)
      EXPECT_NE(run.output.find(text), std::string::npos) << flags << ": " << run.output;
  };
  expect_refused("--speed fast", {"--speed", "'fast'"});
  expect_refused("--speed 2x", {"--speed", "'2x'"});
  expect_refused("--speed 20", {"--speed", "0.25 .. 16", "'20'"});
  expect_refused("--speed 0", {"--speed", "'0'"});  // unpaced is spelt 'max'
  expect_refused("--speed max --serve 127.0.0.1:47150junk", {"--serve", "'127.0.0.1:47150junk'"});
  expect_refused("--speed max --serve 127.0.0.1:65536", {"--serve", "'127.0.0.1:65536'"});
  expect_refused("--speed max --osc nosuchhost.invalid:9000", {"--osc", "nosuchhost.invalid:9000"});
  // Not an address of this machine: it cannot be bound.
  expect_refused("--speed max --serve 10.255.255.1:80", {"--serve", "10.255.255.1:80"});
  expect_refused("--speed max --view 10.255.255.1:80", {"--view", "10.255.255.1:80"});
}

// A history too short for a refinement's neighbourhood is refused before any frame, naming the
// flag and the minimum at the take's rate; the minimum itself runs.
TEST(Cli, AStreamRefusesAHistoryShorterThanARefinementModels) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string take = take_args(testing::data_path("cmu/13_30.amc"));
  const std::string minimum = std::to_string(minimum_history(StreamParams{}));
  for (const std::string command : {"stream", "replay --quiet --speed max"}) {
    const CliRun refused = run_cli(command + " " + take + " --history 1000");
    EXPECT_NE(refused.exit_code, 0) << command << ": " << refused.output;
    for (const std::string& text : {std::string("--history"), "at least " + minimum + " frames"})
      EXPECT_NE(refused.output.find(text), std::string::npos) << command << ": " << refused.output;
  }
  const CliRun accepted = run_cli("stream " + take + " --history " + minimum);
  EXPECT_EQ(accepted.exit_code, 0) << accepted.output.substr(0, 400);
  EXPECT_NE(accepted.output.find("\"history\":" + minimum), std::string::npos);  // recorded
}

// An AMC take of 13_30's skeleton whose refinement outwaits the shortest history, as the
// Streaming test's synthetic features do: 13_30's first pose cycling, a step at frame 1000, then
// from frame 1100 a drift that keeps accelerating for 1500 frames (the detector's peak moves on
// for seconds, and the change before it waits).
std::string drifting_take_amc() {
  const int frames = 4600, step = 1000, drift = 1100, drift_frames = 1500;
  std::ifstream first(testing::data_path("cmu/13_30.amc"));
  std::string line;
  std::ostringstream amc;
  for (int header = 0; header < 3 && std::getline(first, line); ++header) amc << line << "\n";
  std::getline(first, line);                                      // "1"
  std::vector<std::pair<std::string, std::vector<double>>> pose;  // 13_30's first frame
  while (std::getline(first, line) && line.find_first_not_of("0123456789\r") != std::string::npos) {
    std::istringstream values(line);
    auto& [bone, dofs] = pose.emplace_back();
    values >> bone;
    for (double v = 0; values >> v;) dofs.push_back(v);
  }
  for (int t = 0; t < frames; ++t) {
    const int u = std::clamp(t - drift, 0, drift_frames);
    const double level = std::clamp((t - step) / 60.0, 0.0, 1.0) + 1e-6 * u * u;
    const double cycle = t < step ? 0.3 : 0.05;
    const double phase = 2 * std::numbers::pi * t;
    amc << t + 1 << "\n";
    for (int j = 0; j < static_cast<int>(pose.size()); ++j) {
      const auto& [bone, dofs] = pose[j];
      amc << bone;
      for (int k = 0; k < static_cast<int>(dofs.size()); ++k) {
        const double shift = bone == "root"
                                 ? (k < 3 ? 0 : level + cycle * std::sin(phase / 70 + k - 3))
                                 : level * (1 + 0.1 * ((j + k) % 5)) +
                                       cycle * std::sin(phase / 70 + j + k) +
                                       0.03 * std::sin(phase / 130 + 2 * (j + k));
        amc << ' ' << dofs[k] + 20 * shift;  // degrees
      }
      amc << "\n";
    }
  }
  return amc.str();
}

// When a refinement outwaits the history, `stream` and `replay` say so on stderr, naming the take and
// --history; the default history holds it.
TEST(Cli, AStreamSaysWhenItsHistoryClippedARefinement) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string take = take_args(write_temp("drift.amc", drifting_take_amc()));
  const std::string settings = " --method divergence --gmm-context 480";
  StreamParams params;
  params.segmenter.method = Method::divergence;
  params.segmenter.refine.context = 480;
  const std::string minimum = std::to_string(minimum_history(params));
  for (const std::string command : {"stream", "replay --quiet --speed max"}) {
    const CliRun shortest = run_cli(command + " " + take + " --history " + minimum + settings);
    EXPECT_EQ(shortest.exit_code, 0) << command << ": " << shortest.output;
    for (const std::string& text : {std::string("mocapseg_cli_drift: 1 refinement modelled"),
                                    "(--history " + minimum + ")"})
      EXPECT_NE(shortest.output.find(text), std::string::npos) << command << ": " << text;
    const CliRun whole = run_cli(command + " " + take + settings);
    EXPECT_EQ(whole.exit_code, 0) << command << ": " << whole.output;
    EXPECT_EQ(whole.output.find("modelled fewer frames"), std::string::npos) << command;
  }
}

// Labels of another length are most likely another take's: eval says so (and scores them as
// read_truth clips them); --tol adds its column to the table.
TEST(Cli, EvalWarnsOfLabelsOfAnotherLengthAndShowsTheExtraTolerance) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string take = take_args(testing::data_path("cmu/13_30.amc"));
  const std::string other_labels = testing::data_path("truth/14_14.txt");
  const CliRun other = run_cli("eval " + take + " --truth " + other_labels + " --tol 30");
  EXPECT_EQ(other.exit_code, 0) << other.output;
  EXPECT_NE(other.output.find("labels 4656 frames (at 120 fps) and take 13_30 has 2465"),
            std::string::npos)
      << other.output;
  EXPECT_NE(other.output.find("|d|@60   F1@30\n"), std::string::npos) << other.output;
  const CliRun own = run_cli("eval " + take + " --truth " + testing::data_path("truth/13_30.txt"));
  EXPECT_EQ(own.exit_code, 0) << own.output;
  EXPECT_EQ(own.output.find("are they this take's"), std::string::npos) << own.output;
  EXPECT_NE(own.output.find("|d|@60\n"), std::string::npos) << own.output;  // no extra column
}

// A segmentation scored from stdin is reported with the parameters it was made with, not
// eval's own defaults.
TEST(Cli, EvalRecordsTheParametersOfTheSegmentationItScores) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const CliRun segmented =
      run_cli("segment " + take_args(testing::data_path("cmu/13_30.amc")) + " --method paper");
  ASSERT_EQ(segmented.exit_code, 0) << segmented.output;
  const std::string input = write_temp("paper_seg.json", segmented.output);
  const CliRun run = run_cli("eval --truth " + testing::data_path("truth/13_30.txt") +
                             " --format json < " + input);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(nlohmann::json::parse(run.output).at("params").at("method"), "paper");
}

// Bad values and wrong inputs are named in words: the flag and what it must be, the suite line
// and the file it lists, the format eval reads.
TEST(Cli, BadValuesAndWrongInputsAreNamedInWords) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string take = take_args(testing::data_path("cmu/13_30.amc"));
  const auto expect_refused = [](const std::string& arguments, const std::string& named) {
    const CliRun run = run_cli(arguments);
    EXPECT_NE(run.exit_code, 0) << arguments;
    EXPECT_NE(run.output.find(named), std::string::npos) << arguments << ": " << run.output;
    EXPECT_EQ(run.output.find("17976931348623157"), std::string::npos) << run.output;  // DBL_MAX
  };
  expect_refused("segment " + take + " --fps -5", "--fps: must be at least 0, got -5");
  expect_refused("segment " + take + " --divergence-step 0",
                 "--divergence-step: must be above 0, got 0");
  expect_refused("replay " + take + " --ring 1000", "--ring: must be a power of two");
  const std::string truth = testing::data_path("truth/13_30.txt");
  expect_refused("eval --suite " + truth, "13_30.txt:1: expected 'ASF AMC TRUTH'; ASF ");
  expect_refused("eval --suite /dev/zero", "/dev/zero: a suite is a text file");  // not for ever
  expect_refused("segment --asf /dev/zero --amc /dev/zero", "/dev/zero:1: expected text");
  const std::string csv = write_temp("seg.csv", "take,segment,start,end,frames\n13_30,0,0,9,10\n");
  expect_refused("eval --truth " + truth + " < " + csv, "eval reads the JSON of `segment`");
}

// Values no take can use are refused by the flag, before any frame, in words: durations beyond
// 2^20 frames and rates beyond 10 kHz (that overflowed an int inside, and crashed), NaN and
// infinities. A window shorter than its samples at the take's rate names its flags.
TEST(Cli, OutOfRangeValuesAreRefusedByTheirFlag) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string take = take_args(testing::data_path("cmu/13_30.amc")) + " --frames 400";
  const auto expect_refused = [&](const std::string& command, const std::string& flags,
                                  const std::string& named) {
    const CliRun run = run_cli(command + " " + take + " " + flags);
    EXPECT_GE(run.exit_code, 1) << flags;
    EXPECT_LT(run.exit_code, 128) << flags << ": " << run.output;  // not killed by a signal
    EXPECT_NE(run.output.find(named), std::string::npos) << flags << ": " << run.output;
  };
  for (const std::string flag : {"--sigma", "--sample-step", "--split-motion-lag",
                                 "--gmm-context", "--before", "--min-segment"})
    expect_refused("segment", flag + " 2147483600",
                   flag + ": must be at most 1048576, got 2147483600");
  expect_refused("stream", "--gmm-context 2147483600", "--gmm-context: must be at most 1048576");
  expect_refused("segment", "--fps 1e308", "--fps: must be at most 10000, got 1e308");
  expect_refused("segment", "--shrinkage nan", "--shrinkage: must be a number");
  expect_refused("segment", "--tval inf", "--tval: must be finite, got inf");
  expect_refused("segment", "--seed -1", "--seed: must be at least 0, got -1");
  expect_refused("segment", "--fps 0.1", "(--before, --after) need 2 samples of --sample-step");
  expect_refused("segment", "--before 1048576", "samples of --sample-step together, more than");
}

// A BVH whose Frame Time makes a rate above 10 kHz is refused naming the file (its frame counts
// would overflow); --fps gives the take's rate instead.
TEST(Cli, ABvhFrameTimeAboveTheHighestRateIsNamed) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  std::ifstream original(testing::data_path("bvh/131_01.bvh"), std::ios::binary);
  std::string text(std::istreambuf_iterator<char>(original), {});
  const std::size_t at = text.find("Frame Time:");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, text.find_first_of("\r\n", at) - at, "Frame Time: 1e-9");
  const std::string bvh = write_temp("fast.bvh", text);
  const CliRun refused = run_cli("segment --bvh " + bvh);
  EXPECT_EQ(refused.exit_code, 1) << refused.output;
  EXPECT_NE(refused.output.find(bvh + ": Frame Time 1e-09 s is 1e+09 frames per second, above "
                                      "the 10000 a take may have"),
            std::string::npos)
      << refused.output;
  const CliRun given = run_cli("segment --bvh " + bvh + " --fps 120 --format csv");
  EXPECT_EQ(given.exit_code, 0) << given.output;
}

// Segmentations on eval's stdin that are not what `segment` or `stream` writes are named by
// field, with what was given: a count beyond an int (it was cast and wrapped), a fraction of a
// frame, text for a rate.
TEST(Cli, EvalNamesTheFieldOfStdinThatIsWrong) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string truth = testing::data_path("truth/13_30.txt");
  const auto expect_refused = [&](const std::string& input, const std::string& named) {
    const CliRun run = run_cli("eval --truth " + truth + " < " + write_temp("stdin.json", input));
    EXPECT_EQ(run.exit_code, 1) << input << ": " << run.output;
    EXPECT_NE(run.output.find(named), std::string::npos) << input << ": " << run.output;
  };
  expect_refused(R"({"frames":1e30,"segments":[{"start":0,"end":2464}]})",
                 "stdin: frames must be a whole number from 1, got 1e+30");
  expect_refused(R"({"frames":2465,"segments":[{"start":0,"end":9223372036854775807}]})",
                 "stdin: segments[0].end must be a whole number from 0, got 9223372036854775807");
  expect_refused(R"({"frames":2465,"segments":[{"start":0.5,"end":2464}]})",
                 "segments[0].start must be a whole number from 0, got 0.5");
  expect_refused(R"({"frames":2465,"fps":"x","segments":[]})", "stdin: fps must be a frame rate");
  expect_refused("{}", "stdin: no \"frames\" count");
  expect_refused("[]", "stdin:1: not a JSON object");
  expect_refused("{\"type\":\"provisional\",\"id\":\"x\",\"frame\":3,\"emitted_at\":5}\n"
                 "{\"type\":\"end\",\"frames\":2465,\"segments\":[{\"start\":0,\"end\":2464}]}\n",
                 "stdin: a provisional event: id must be a whole number from 0, got \"x\"");
  // What `segment` writes, pretty-printed, is read whole.
  const CliRun pretty = run_cli(
      "eval --truth " + truth + " < " +
      write_temp("pretty.json", "{\n  \"frames\": 2465,\n  \"segments\": [{\"start\": 0, \"end\": "
                                "2464}]\n}\n"));
  EXPECT_EQ(pretty.exit_code, 0) << pretty.output;
}

// A take named with bytes that are not UTF-8 (a file name, a trigger) still gets its JSON,
// the bytes replaced, from every command that writes it.
TEST(Cli, ATakeNameThatIsNotUtf8StillGetsItsJson) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto folder = std::filesystem::temp_directory_path() / "mocapseg_cli_utf8";
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  const auto amc = folder / "bad\xffname.amc";
  std::filesystem::copy_file(testing::data_path("cmu/13_30.amc"), amc);
  const std::string take =
      "--asf " + testing::data_path("cmu/13.asf") + " --amc '" + amc.string() + "'";
  const CliRun segment = run_cli("segment " + take + " --frames 600");
  ASSERT_EQ(segment.exit_code, 0) << segment.output;
  EXPECT_EQ(nlohmann::json::parse(segment.output)["take"], "bad\xef\xbf\xbdname");  // U+FFFD
  const CliRun eval = run_cli("eval " + take + " --truth " + testing::data_path("truth/13_30.txt") +
                              " --format json");
  ASSERT_EQ(eval.exit_code, 0) << eval.output;
  EXPECT_TRUE(nlohmann::json::parse(eval.output).is_object()) << eval.output;
  const CliRun replay = run_cli("replay --speed max --quiet --to 599 " + take + " --out " +
                                (folder / "out").string());
  EXPECT_EQ(replay.exit_code, 0) << replay.output;
  EXPECT_TRUE(std::filesystem::exists(folder / "out" / "bad\xffname.segments.json"));
  std::filesystem::remove_all(folder);
}

// An SVG that cannot be written is an error naming it, after the segmentation went out.
TEST(Cli, AFigureThatCannotBeWrittenKeepsTheSegmentation) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const CliRun run = run_cli("segment " + take_args(testing::data_path("cmu/13_30.amc")) +
                             " --frames 600 --format csv --svg /nonexistent/13_30.svg");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("take,segment,start,end,frames\n13_30,0,0,"), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("/nonexistent/13_30.svg"), std::string::npos) << run.output;
}

// The README's figure is what the command it quotes draws today, byte for byte.
TEST(Cli, TheReadmesFigureIsWhatItsCommandDraws) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto drawn = std::filesystem::temp_directory_path() / "mocapseg_cli_13_30.svg";
  const CliRun run = run_cli("segment " + take_args(testing::data_path("cmu/13_30.amc")) +
                             " --truth " + testing::data_path("truth/13_30.txt") + " --svg " +
                             drawn.string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto contents = [](const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string committed =
      contents(std::filesystem::path(MOCAPSEG_SOURCE_DIR) / "docs/figures/13_30.svg");
  ASSERT_FALSE(committed.empty());
  EXPECT_TRUE(contents(drawn) == committed)
      << "docs/figures/13_30.svg is stale: redraw it with the README's command";
}

TEST(Cli, UnknownOptionValueIsRejected) {
  const CliRun run = run_cli("segment --asf a --amc b --refine sideways");
  EXPECT_NE(run.exit_code, 0);
}

}  // namespace
}  // namespace mocapseg
