// `mocapseg replay` run as a user runs it: the live runtime end to end on a shared take.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "data_paths.hpp"
#include "mocapseg/acclaim.hpp"
#include "mocapseg/bvh.hpp"

namespace mocapseg {
namespace {

std::string take_args() {
  return " --asf " + testing::data_path("cmu/13.asf") + " --amc " +
         testing::data_path("cmu/13_30.amc");
}

std::string run_capture(const std::string& arguments) {
  FILE* pipe = popen((std::string(MOCAPSEG_CLI) + " " + arguments + " 2>/dev/null").c_str(), "r");
  std::string output;
  char buffer[4096];
  while (pipe != nullptr && std::fgets(buffer, sizeof buffer, pipe) != nullptr) output += buffer;
  if (pipe != nullptr) pclose(pipe);
  return output;
}

nlohmann::json last_line(const std::string& output) {
  const auto end = output.find_last_not_of('\n');
  const auto start = output.rfind('\n', end);
  return nlohmann::json::parse(output.substr(start == std::string::npos ? 0 : start + 1));
}

TEST(LiveCli, ReplayAtMaxSpeedEndsWithTheStreamingSegmentation) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto replayed = last_line(run_capture("replay --speed max" + take_args()));
  const auto streamed = last_line(run_capture("stream" + take_args()));
  ASSERT_EQ(replayed["type"], "end");
  EXPECT_EQ(replayed["frames"], 2465);
  EXPECT_EQ(replayed["dropped"], 0);  // --speed max blocks instead of dropping
  EXPECT_EQ(replayed["segments"], streamed["segments"]);
}

TEST(LiveCli, ReplayWritesSidecarsWhenTheTakeEnds) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto folder = std::filesystem::temp_directory_path() / "mocapseg_sidecars";
  std::filesystem::remove_all(folder);
  (void)run_capture("replay --quiet --speed max --to 599 --out " + folder.string() + take_args());
  std::ifstream json_file(folder / "13_30.segments.json");
  ASSERT_TRUE(json_file) << "no JSON sidecar";
  const auto sidecar = nlohmann::json::parse(json_file);
  EXPECT_EQ(sidecar["take"], "13_30");
  EXPECT_EQ(sidecar["segments"].back()["end"], 599);
  std::ifstream csv(folder / "13_30.segments.csv");
  std::string comment, header;
  std::getline(csv, comment);
  std::getline(csv, header);
  EXPECT_EQ(header, "take,fps,segment,start,end,status,revision");
}

TEST(LiveCli, ReplayAndStreamCutTheSameClipsAsSegmentEachTheFramesOfItsSegment) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto offline = std::filesystem::temp_directory_path() / "mocapseg_clips_segment";
  std::filesystem::remove_all(offline);
  const auto segmentation =
      nlohmann::json::parse(run_capture("segment --clips " + offline.string() + take_args()));
  const Skeleton skeleton = read_asf(testing::data_path("cmu/13.asf"));
  const Motion take = read_amc(testing::data_path("cmu/13_30.amc"), skeleton);
  const auto& segments = segmentation["segments"];
  ASSERT_GE(segments.size(), 2u);
  for (std::size_t k = 0; k < segments.size(); ++k) {
    SCOPED_TRACE("segment " + std::to_string(k));
    const Motion clip = read_amc(
        (offline / ("13_30.segment-" + std::to_string(k) + ".amc")).string(), skeleton);
    const int start = segments[k]["start"], end = segments[k]["end"];
    ASSERT_EQ(clip.frames(), end - start + 1);
    EXPECT_TRUE(clip.channels == take.channels.middleRows(start, clip.frames()));
  }
  EXPECT_FALSE(std::filesystem::exists(
      offline / ("13_30.segment-" + std::to_string(segments.size()) + ".amc")));
  // The stream ends with the offline segmentation, so its clips are the same bytes.
  for (const std::string command : {"replay --quiet --speed max", "stream"}) {
    SCOPED_TRACE(command);
    const auto streamed = std::filesystem::temp_directory_path() / "mocapseg_clips_streamed";
    std::filesystem::remove_all(streamed);
    (void)run_capture(command + " --clips " + streamed.string() + take_args());
    for (std::size_t k = 0; k < segments.size(); ++k) {
      const std::string name = "13_30.segment-" + std::to_string(k) + ".amc";
      std::ifstream a(offline / name), b(streamed / name);
      ASSERT_TRUE(b) << "no " << name;
      EXPECT_EQ(std::string(std::istreambuf_iterator<char>(a), {}),
                std::string(std::istreambuf_iterator<char>(b), {}))
          << name;
    }
  }
}

TEST(LiveCli, ABvhTakeIsCutIntoBvhClipsOfItsOwnHierarchy) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string bvh = testing::data_path("bvh/131_01.bvh");
  const BvhTake take = read_bvh(bvh);
  for (const std::string command : {"segment", "replay --quiet --speed max"}) {
    SCOPED_TRACE(command);
    const auto folder = std::filesystem::temp_directory_path() / "mocapseg_clips_bvh";
    std::filesystem::remove_all(folder);
    (void)run_capture(command + " --clips " + folder.string() + " --bvh " + bvh);
    // Segment k's clip is the take's frames from where the clips before it end.
    int start = 0;
    for (int k = 0;; ++k) {
      const auto path = folder / ("131_01.segment-" + std::to_string(k) + ".bvh");
      if (!std::filesystem::exists(path)) break;
      const BvhTake clip = read_bvh(path.string());
      ASSERT_LE(start + clip.motion.frames(), take.motion.frames());
      EXPECT_TRUE(clip.motion.channels ==
                  take.motion.channels.middleRows(start, clip.motion.frames()));
      EXPECT_EQ(clip.frame_time(), take.frame_time());
      start += clip.motion.frames();
    }
    EXPECT_EQ(start, take.motion.frames()) << "the clips hold every frame once";
  }
}

TEST(LiveCli, FilesThatCannotBeWrittenAreNamedWhileEventsAndOtherFilesAreKept) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto temp = std::filesystem::temp_directory_path();
  const auto blocker = temp / "mocapseg_not_a_folder";  // a file where a folder should be
  const auto clips = temp / "mocapseg_clips_kept";
  std::filesystem::remove_all(blocker);
  std::filesystem::remove_all(clips);
  std::ofstream(blocker.string()) << "a file\n";
  const auto out = temp / "mocapseg_unwritable.out", err = temp / "mocapseg_unwritable.err";
  const int status = std::system((std::string(MOCAPSEG_CLI) + " replay --speed max --to 599" +
                                  take_args() + " --out " + (blocker / "sidecars").string() +
                                  " --clips " + clips.string() + " > " + out.string() + " 2> " +
                                  err.string())
                                     .c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_NE(WEXITSTATUS(status), 0) << "a file asked for and not written is an error";
  std::ifstream events(out);
  const std::string lines(std::istreambuf_iterator<char>(events), {});
  EXPECT_EQ(last_line(lines)["type"], "end") << "every event is out";
  std::ifstream messages(err);
  const std::string stderr_text(std::istreambuf_iterator<char>(messages), {});
  EXPECT_NE(stderr_text.find(blocker.string()), std::string::npos) << stderr_text;
  EXPECT_TRUE(std::filesystem::exists(clips / "13_30.segment-0.amc")) << "the clips are written";
}

// A process appending to an existing log continues its numbering: `since <seq>` then never
// mistakes an old line for a new one.
TEST(LiveCli, ASecondReplayIntoTheSameEventLogContinuesItsSeq) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto log = std::filesystem::temp_directory_path() / "mocapseg_appended.log";
  std::filesystem::remove(log);
  const auto seqs = [&log] {
    std::vector<std::uint64_t> all;
    std::ifstream in(log);
    for (std::string line; std::getline(in, line);)
      all.push_back(nlohmann::json::parse(line).at("seq").get<std::uint64_t>());
    return all;
  };
  const std::string replay = "replay --quiet --speed max --to 1199 --events " + log.string();
  (void)run_capture(replay + take_args());
  const std::size_t first_run = seqs().size();
  ASSERT_GE(first_run, 2u);
  (void)run_capture(replay + take_args());
  const auto both = seqs();
  ASSERT_EQ(both.size(), 2 * first_run);
  for (std::size_t i = 0; i < both.size(); ++i) EXPECT_EQ(both[i], i + 1) << "line " << i;
}

TEST(LiveCli, LatencyCountsTheTakesSecondsAtItsRate) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  for (const char* fps : {"120", "60"}) {
    const auto report = nlohmann::json::parse(
        run_capture(std::string("latency --speed max --to 599 --fps ") + fps + take_args()));
    EXPECT_DOUBLE_EQ(report["take_seconds"].get<double>(), 600 / std::stod(fps)) << fps;
  }
}

TEST(LiveCli, KilledMidTakeLeavesALogWhoseEveryLineParses) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto log = std::filesystem::temp_directory_path() / "mocapseg_killed.log";
  std::filesystem::remove(log);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const std::string asf = testing::data_path("cmu/13.asf");
    const std::string amc = testing::data_path("cmu/13_30.amc");
    execl(MOCAPSEG_CLI, MOCAPSEG_CLI, "replay", "--quiet", "--speed", "4", "--events",
          log.c_str(), "--asf", asf.c_str(), "--amc", amc.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // 13_30 at 4x lasts 5 s; its first boundary events come within 2.5 s.
  std::this_thread::sleep_for(std::chrono::milliseconds(3000));
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "replay ended before it was killed";
  std::ifstream in(log);
  std::string line;
  int lines = 0;
  while (std::getline(in, line)) {
    EXPECT_TRUE(nlohmann::json::accept(line)) << line;
    ++lines;
  }
  EXPECT_GT(lines, 0);
}

}  // namespace
}  // namespace mocapseg
