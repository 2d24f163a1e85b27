#include "mocapseg/replay/replay_driver.hpp"

#include <gtest/gtest.h>
#include <pthread.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "data_paths.hpp"

namespace mocapseg::replay {
namespace {

using mocapseg::testing::data_path;

/// A root with six channels and `frames` frames; value (f, c) = 100 f + c, so every row is
/// recognisable.
std::pair<Skeleton, Motion> synthetic_take(int frames) {
  Skeleton skeleton;
  skeleton.name = "synthetic";
  Bone root;
  root.name = "root";
  root.dofs = {Dof::tx, Dof::ty, Dof::tz, Dof::rx, Dof::ry, Dof::rz};
  skeleton.bones.push_back(root);
  skeleton.channels = 6;
  Motion motion;
  motion.channels.resize(frames, 6);
  for (int f = 0; f < frames; ++f)
    for (int c = 0; c < 6; ++c) motion.channels(f, c) = 100.0 * f + c;
  return {skeleton, motion};
}

ReplayDriver synthetic_driver(int frames, ReplayOptions options) {
  auto [skeleton, motion] = synthetic_take(frames);
  return ReplayDriver(std::move(skeleton), std::move(motion), options);
}

/// What a callback saw; written on the replay thread, read by the test after wait() or stop()
/// (the join orders the writes before the reads).
struct Received {
  std::vector<int> numbers;
  std::vector<std::vector<double>> rows;
  std::vector<double> timestamps;
  ReplayDriver::Callback callback() {
    return [this](const Frame& frame) {
      numbers.push_back(frame.number);
      rows.emplace_back(frame.channels, frame.channels + 6);
      timestamps.push_back(frame.timestamp);
    };
  }
};

/// Waits (yielding, no clock) until the driver has sent at least `frames` frames.
void wait_for_frames(const ReplayDriver& driver, std::int64_t frames) {
  while (driver.status().frames < frames) std::this_thread::yield();
}

TEST(ReplayDriver, MaxSpeedDeliversTheRangeInOrder) {
  ReplayDriver driver = synthetic_driver(10, {.speed = 0, .from = 2, .to = 7});
  Received received;
  driver.start(received.callback());
  driver.wait();
  const SourceStatus status = driver.status();
  EXPECT_FALSE(status.running);
  EXPECT_EQ(status.frames, 6);
  EXPECT_EQ(status.last_error, "");
  EXPECT_EQ(received.numbers, (std::vector<int>{2, 3, 4, 5, 6, 7}));
  for (std::size_t i = 0; i < received.rows.size(); ++i)
    for (int c = 0; c < 6; ++c)
      EXPECT_EQ(received.rows[i][static_cast<std::size_t>(c)],
                driver.motion().channels(received.numbers[i], c));
  for (std::size_t i = 1; i < received.timestamps.size(); ++i)
    EXPECT_GE(received.timestamps[i], received.timestamps[i - 1]);  // one steady clock
  EXPECT_TRUE(driver.pacing_errors().empty());                      // unpaced: no deadlines
}

TEST(ReplayDriver, DefaultRangeIsTheWholeTake) {
  ReplayDriver driver = synthetic_driver(5, {.speed = 0});
  EXPECT_EQ(driver.options().to, 4);
  EXPECT_EQ(driver.options().fps, 120.0);
  Received received;
  driver.start(received.callback());
  driver.wait();
  EXPECT_EQ(received.numbers, (std::vector<int>{0, 1, 2, 3, 4}));
}

TEST(ReplayDriver, LoopRepeatsTheRange) {
  ReplayDriver driver = synthetic_driver(10, {.speed = 0, .loop = true, .from = 3, .to = 5});
  Received received;
  driver.start(received.callback());
  wait_for_frames(driver, 10);
  EXPECT_TRUE(driver.status().running);  // a loop only ends when stopped
  driver.stop();
  EXPECT_FALSE(driver.status().running);
  ASSERT_GE(received.numbers.size(), 10U);
  EXPECT_EQ(static_cast<std::int64_t>(received.numbers.size()), driver.status().frames);
  for (std::size_t i = 0; i < received.numbers.size(); ++i)
    EXPECT_EQ(received.numbers[i], 3 + static_cast<int>(i % 3)) << i;
}

TEST(ReplayDriver, StopMidStreamWakesAPacingWait) {
  // One frame every 4 s (1 fps at quarter speed): stop() must not wait out the deadline.
  ReplayDriver driver = synthetic_driver(100, {.speed = 0.25, .fps = 1});
  Received received;
  driver.start(received.callback());
  wait_for_frames(driver, 1);  // frame 0 is due at once; frame 1 is 4 s away
  driver.stop();
  const SourceStatus status = driver.status();
  EXPECT_FALSE(status.running);
  EXPECT_GE(status.frames, 1);
  EXPECT_LT(status.frames, 100);
  for (std::size_t i = 0; i < received.numbers.size(); ++i)
    EXPECT_EQ(received.numbers[i], static_cast<int>(i));
  ASSERT_EQ(driver.pacing_errors().size(), static_cast<std::size_t>(status.frames));
}

TEST(ReplayDriver, PacedReplayRecordsAPacingErrorPerFrame) {
  ReplayDriver driver = synthetic_driver(20, {.speed = 16, .fps = 1000});
  Received received;
  driver.start(received.callback());
  driver.wait();
  EXPECT_EQ(received.numbers.size(), 20U);
  const auto errors = driver.pacing_errors();
  ASSERT_EQ(errors.size(), 20U);
  for (double error : errors) EXPECT_GE(error, 0.0);  // a frame never leaves before its deadline
}

TEST(ReplayDriver, CallbackExceptionsAreReportedNotThrown) {
  ReplayDriver driver = synthetic_driver(10, {.speed = 0});
  driver.start([](const Frame& frame) {
    if (frame.number == 3) throw std::runtime_error("sink failed at frame 3");
  });
  driver.wait();
  const SourceStatus status = driver.status();
  EXPECT_FALSE(status.running);
  EXPECT_EQ(status.frames, 3);
  EXPECT_EQ(status.last_error, "sink failed at frame 3");
  // A new start() clears the error.
  driver.start([](const Frame&) {});
  driver.wait();
  EXPECT_EQ(driver.status().last_error, "");
  EXPECT_EQ(driver.status().frames, 10);
}

TEST(ReplayDriver, ThreadIsNamedAndStartTwiceIsRefused) {
  ReplayDriver driver = synthetic_driver(10, {.speed = 0, .loop = true});
  std::string name;
  driver.start([&name](const Frame& frame) {
    if (frame.number != 0 || !name.empty()) return;
    char buffer[16] = {};
    pthread_getname_np(pthread_self(), buffer, sizeof buffer);
    name = buffer;
  });
  EXPECT_THROW(driver.start([](const Frame&) {}), std::logic_error);
  EXPECT_THROW((void)driver.pacing_errors(), std::logic_error);
  wait_for_frames(driver, 1);
  driver.stop();
  EXPECT_EQ(name, "mocapseg-replay");
}

TEST(ReplayDriver, StopFromTheCallbackEndsTheReplay) {
  ReplayDriver driver = synthetic_driver(10, {.speed = 0, .loop = true});
  driver.start([&driver](const Frame& frame) {
    if (frame.number == 4) driver.stop();
  });
  driver.wait();
  EXPECT_EQ(driver.status().frames, 5);
}

TEST(ReplayDriver, RejectsBadOptions) {
  const auto make = [](ReplayOptions options) { (void)synthetic_driver(10, options); };
  EXPECT_THROW(make({.speed = 0.1}), std::invalid_argument);
  EXPECT_THROW(make({.speed = 17}), std::invalid_argument);
  EXPECT_THROW(make({.speed = -1}), std::invalid_argument);
  EXPECT_THROW(make({.from = 5, .to = 4}), std::invalid_argument);
  EXPECT_THROW(make({.to = 10}), std::invalid_argument);
  EXPECT_THROW(make({.from = -1}), std::invalid_argument);
  EXPECT_THROW(make({.fps = -120}), std::invalid_argument);
  EXPECT_NO_THROW(make({.speed = 0.25}));
  EXPECT_NO_THROW(make({.speed = 16, .from = 9, .to = 9}));
  auto [skeleton, motion] = synthetic_take(3);
  skeleton.channels = 5;
  EXPECT_THROW((void)ReplayDriver(skeleton, motion), std::invalid_argument);
}

TakeFiles take_files(std::string asf, std::string amc, std::string bvh = "") {
  TakeFiles files;
  files.asf = std::move(asf);
  files.amc = std::move(amc);
  files.bvh = std::move(bvh);
  return files;
}

TEST(ReplayDriver, ReadTakeChoosesTheReaderByWhichFilesAreGiven) {
  EXPECT_THROW((void)read_take(take_files("13.asf", "")), std::invalid_argument);
  EXPECT_THROW((void)read_take(take_files("", "13_30.amc")), std::invalid_argument);
  EXPECT_THROW((void)read_take(take_files("", "131_01.amc", "131_01.bvh")), std::invalid_argument);

  if (std::filesystem::exists(data_path("bvh/131_01.bvh"))) {
    // A BVH is read as one whatever its name: its flag said what it is.
    const auto renamed = std::filesystem::temp_directory_path() / "mocapseg_replay_bvh.txt";
    std::filesystem::copy_file(data_path("bvh/131_01.bvh"), renamed,
                               std::filesystem::copy_options::overwrite_existing);
    TakeFiles files = take_files("", "", renamed.string());
    const ReplayDriver bvh(read_take(files), {.speed = 0});
    EXPECT_NEAR(bvh.options().fps, 1 / 0.0083333, 1e-9);
    EXPECT_EQ(bvh.motion().frames(), 994);
    EXPECT_EQ(bvh.options().to, 993);
    files.frames = 100;
    files.fps = 60;
    const RecordedTake slower = read_take(files);
    EXPECT_EQ(slower.fps, 60.0);  // an explicit rate wins over the file's
    EXPECT_EQ(slower.bvh_layout.frame_time, 1 / 60.0);
    EXPECT_EQ(slower.motion.frames(), 100);
    EXPECT_EQ(ReplayDriver(slower, {.fps = 120}).options().fps, 60.0);  // played at its rate
  }
  MOCAPSEG_REQUIRE_SHARED_DATA();
  ReplayDriver amc(read_take(take_files(data_path("cmu/13.asf"), data_path("cmu/13_30.amc"))),
                   {.speed = 0, .from = 100, .to = 109});
  EXPECT_EQ(amc.options().fps, 120.0);
  EXPECT_EQ(amc.skeleton().channels, amc.motion().channels.cols());
  int frames = 0;
  amc.start([&frames](const Frame&) { ++frames; });
  amc.wait();
  EXPECT_EQ(frames, 10);
}

}  // namespace
}  // namespace mocapseg::replay
