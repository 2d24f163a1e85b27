// Loopback integration tests of `mocapseg live` with real sockets: a sender in the test streams
// CMU 13_30 (2465 frames, five segments) as Xsens MVN datagrams, or serves it as a NatNet server
// (handshake, model definitions, frames), at the capture rate, 120 fps, as a capture system
// would. The final segmentation must be replay's of the same frames: the senders stream each CMU
// bone's world rotation, which the receiver maps back exactly up to float32 precision.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/multicast.hpp>
#include <boost/asio/ip/udp.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_process.hpp"
#include "data_paths.hpp"
#include "mocapseg/drivers/mvn_protocol.hpp"
#include "mocapseg/drivers/natnet_protocol.hpp"
#include "mocapseg/drivers/network_receiver.hpp"
#include "mocapseg/drivers/pose_mapping.hpp"
#include "mocapseg/kinematics.hpp"

namespace mocapseg {
namespace {

namespace asio = boost::asio;
using udp = asio::ip::udp;
using namespace std::chrono_literals;
using testing::Cli;
using testing::last_line;
using testing::read_file;

constexpr int kFrames = 2465;  // all of 13_30
constexpr auto kPeriod = std::chrono::microseconds(1'000'000 / 120);

std::string asf_path() { return testing::data_path("cmu/13.asf"); }

/// Every frame's per-bone world poses, as a capture system would stream them.
std::vector<std::vector<drivers::SegmentPose>> take_poses(const Skeleton& skeleton) {
  const Motion motion = read_amc(testing::data_path("cmu/13_30.amc"), skeleton, kFrames);
  const drivers::PoseMapper mapper(skeleton);
  std::vector<std::vector<drivers::SegmentPose>> poses(
      static_cast<std::size_t>(motion.frames()),
      std::vector<drivers::SegmentPose>(skeleton.bones.size()));
  for (int f = 0; f < motion.frames(); ++f)
    mapper.to_world(motion.channels.row(f).data(), poses[static_cast<std::size_t>(f)]);
  return poses;
}

nlohmann::json replay_segments() {
  static const nlohmann::json segments = [] {
    Cli replay({"replay", "--speed", "max", "--to", std::to_string(kFrames - 1), "--asf",
                asf_path(), "--amc", testing::data_path("cmu/13_30.amc")},
               "net_replay");
    EXPECT_TRUE(replay.wait(120s)) << replay.err();
    return last_line(replay.out());
  }();
  return segments;
}

std::array<float, 3> float3(const Eigen::Vector3d& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

/// Paces sends at absolute deadlines, so a late wake-up does not slow the whole stream.
class Pacer {
 public:
  explicit Pacer(std::chrono::microseconds period = kPeriod) : period_(period) {}
  void next() { std::this_thread::sleep_until(start_ + period_ * ++count_); }

 private:
  std::chrono::microseconds period_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  int count_ = 0;
};

std::vector<std::vector<std::uint8_t>> mvn_sample(const std::vector<drivers::SegmentPose>& poses,
                                                  std::uint32_t sample) {
  std::vector<drivers::mvn::PoseItem> items;
  for (std::size_t b = 0; b < poses.size(); ++b) {
    const Eigen::Quaterniond& q = poses[b].orientation;
    items.push_back({static_cast<std::int32_t>(b + 1),
                     float3(poses[b].position),
                     {static_cast<float>(q.w()), static_cast<float>(q.x()),
                      static_cast<float>(q.y()), static_cast<float>(q.z())}});
  }
  drivers::mvn::Header header;
  header.sample = sample;
  header.time_code = sample * 1000 / 120;
  header.body_segments = static_cast<std::uint8_t>(items.size());
  return drivers::mvn::encode_sample(header, items, 16);  // two datagrams per sample
}

/// `mocapseg live --mvn` on a free loopback port, the skeleton mapping, `more` arguments; and a
/// socket to send it datagrams. `port` is empty when the receiver never said where it listens.
struct MvnLive {
  MvnLive(const std::vector<std::string>& more, const std::string& name)
      : live(arguments(more), name),
        port(live.wait_for_stderr(std::regex("MVN on 127.0.0.1:(\\d+)"), 30s)) {
    if (!port.empty())
      to = udp::endpoint(asio::ip::make_address("127.0.0.1"),
                         static_cast<std::uint16_t>(std::stoi(port)));
  }
  void send(const std::vector<std::vector<std::uint8_t>>& datagrams) {
    for (const auto& d : datagrams) socket.send_to(asio::buffer(d), to);
  }
  static std::vector<std::string> arguments(const std::vector<std::string>& more) {
    std::vector<std::string> all{"live", "--mvn", "127.0.0.1:0", "--mapping", "skeleton",
                                 "--asf", asf_path()};
    all.insert(all.end(), more.begin(), more.end());
    return all;
  }

  Cli live;
  std::string port;
  asio::io_context io;
  udp::socket socket{io, udp::v4()};
  udp::endpoint to;
};

TEST(LiveNetwork, MvnStreamEndsWithReplaysSegmentation) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton skeleton = read_asf(asf_path());
  const auto poses = take_poses(skeleton);
  const auto clips = std::filesystem::temp_directory_path() / "mocapseg_net_mvn_clips";
  std::filesystem::remove_all(clips);
  MvnLive mvn({"--idle", "1.5", "--duration", "60", "--clips", clips.string()}, "net_mvn");
  Cli& live = mvn.live;
  ASSERT_FALSE(mvn.port.empty()) << live.err();
  Pacer pacer;
  for (std::size_t f = 0; f < poses.size(); ++f) {
    auto datagrams = mvn_sample(poses[f], static_cast<std::uint32_t>(f) + 100);
    // Every 50th sample arrives reversed, its first datagram twice: reassembled, not lost.
    if (f % 50 == 0) {
      std::reverse(datagrams.begin(), datagrams.end());
      datagrams.push_back(datagrams.front());
    }
    mvn.send(datagrams);
    pacer.next();
  }
  ASSERT_TRUE(live.wait(60s)) << live.err();
  const auto streamed = last_line(live.out());
  ASSERT_EQ(streamed["type"], "end") << live.out();
  EXPECT_EQ(streamed["frames"], kFrames);
  EXPECT_EQ(streamed["dropped"], 0);
  ASSERT_GE(replay_segments()["segments"].size(), 5u);  // boundaries worth comparing
  EXPECT_EQ(streamed["segments"], replay_segments()["segments"]);
  EXPECT_NE(live.err().find(" 0 lost, 0 late, 50 duplicate, 0 rejected"), std::string::npos)
      << live.err();
  // The take, cut into one AMC clip per segment of the actor's skeleton: every frame once.
  int clip_frames = 0;
  std::size_t clip_count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(clips)) {
    clip_frames += read_amc(entry.path().string(), skeleton).frames();
    ++clip_count;
  }
  EXPECT_EQ(clip_count, streamed["segments"].size());
  EXPECT_EQ(clip_frames, kFrames);
}

// A 60 Hz source segmented as if at 120 would have every window last twice its documented
// duration: the operator is told, with the rate to give.
TEST(LiveNetwork, ASourceAtAnotherRateThanFpsIsNamed) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton skeleton = read_asf(asf_path());
  const auto poses = take_poses(skeleton);
  for (const char* fps : {"120", "60"}) {
    MvnLive mvn({"--fps", fps, "--idle", "1", "--duration", "30"}, std::string("net_rate_") + fps);
    Cli& live = mvn.live;
    ASSERT_FALSE(mvn.port.empty()) << live.err();
    Pacer pacer(std::chrono::microseconds(1'000'000 / 60));
    for (std::size_t f = 0; f < 3 * 120; f += 2) {  // 3 s of 13_30 at 60 Hz
      mvn.send(mvn_sample(poses[f], static_cast<std::uint32_t>(f / 2)));
      pacer.next();
    }
    ASSERT_TRUE(live.wait(30s)) << live.err();
    // The rate is measured on the receiver's clock: about 60, within the check's own 10%.
    std::smatch said;
    const std::string err = live.err();
    const bool named = std::regex_search(
        err, said, std::regex("the source streams about (\\d+) frames/s, --fps is (\\d+)"));
    EXPECT_EQ(named, std::string(fps) == "120") << err;
    if (named) {
      EXPECT_NEAR(std::stod(said[1].str()), 60, 6) << err;
      EXPECT_EQ(said[2].str(), "120");
    }
    EXPECT_EQ(last_line(live.out())["frames"], 180);
  }
}

TEST(LiveNetwork, MvnReceiverCountsLossAndGarbageAndGoesOn) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton skeleton = read_asf(asf_path());
  auto poses = take_poses(skeleton);
  const auto receiver = drivers::make_mvn_receiver(skeleton, drivers::MvnMapping::skeleton, {});
  std::vector<int> numbers;
  receiver->start([&](const Frame& frame) {
    numbers.push_back(frame.number);
    if (numbers.size() == 3) receiver->stop();  // from the callback: asks, the thread ends
  });
  asio::io_context io;
  udp::socket socket(io, udp::v4());
  const udp::endpoint to(asio::ip::make_address("127.0.0.1"), receiver->local_port());
  const std::vector<std::uint8_t> garbage = {'M', 'X', 'T', 'P', '0', '2', 1, 2, 3};
  socket.send_to(asio::buffer(garbage), to);
  for (const std::uint32_t sample : {10u, 13u, 14u})  // 11 and 12 never sent
    for (const auto& d : mvn_sample(poses[sample], sample)) socket.send_to(asio::buffer(d), to);
  receiver->wait();
  const SourceStatus status = receiver->status();
  EXPECT_FALSE(status.running);
  EXPECT_EQ(status.frames, 3);
  EXPECT_EQ(status.dropped, 2);
  EXPECT_EQ(receiver->counts().rejected, 1);
  EXPECT_NE(status.last_error.find("MVN 127.0.0.1:"), std::string::npos) << status.last_error;
  EXPECT_NE(status.last_error.find("rejected"), std::string::npos) << status.last_error;
  EXPECT_EQ(numbers, (std::vector<int>{0, 1, 2}));
  EXPECT_THROW(receiver->start([](const Frame&) {}), std::logic_error);  // a receiver starts once
}

/// Whether `condition` holds within `timeout`, polled.
template <class Condition>
bool eventually(Condition condition, std::chrono::seconds timeout = 10s) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

/// MVN's 23 body segment ids, 1..23.
std::vector<std::int32_t> mvn_body() {
  std::vector<std::int32_t> ids(23);
  std::iota(ids.begin(), ids.end(), 1);
  return ids;
}

/// The datagrams of one MVN sample of the segments `ids` (any pose will do: identity), at most
/// `per_datagram` items each.
std::vector<std::vector<std::uint8_t>> mvn_segments(std::uint32_t sample,
                                                    const std::vector<std::int32_t>& ids,
                                                    std::uint8_t character = 0,
                                                    std::size_t per_datagram = 255) {
  std::vector<drivers::mvn::PoseItem> items;
  for (const std::int32_t id : ids) items.push_back({id, {0, 0, 1}, {1, 0, 0, 0}});
  drivers::mvn::Header header;
  header.sample = sample;
  header.character = character;
  header.body_segments = 23;
  return drivers::mvn::encode_sample(header, items, per_datagram);
}

// Datagrams that passed every format check became frames though they held no pose: 0 items, 23
// items all for segment 1, ids -1, 0, 99999 or 2^31-1 (700 such frames, 0 rejected). A sample
// must give each segment once, by an id MVN has, and every segment the mapping drives.
TEST(LiveNetwork, MvnSamplesThatAreNoPoseAreRejectedNamingTheSender) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto receiver =
      drivers::make_mvn_receiver(read_asf(asf_path()), drivers::MvnMapping::mvn, {});
  std::atomic<int> frames{0};
  receiver->start([&](const Frame&) { ++frames; });
  asio::io_context io;
  udp::socket socket(io, udp::v4());
  const udp::endpoint to(asio::ip::make_address("127.0.0.1"), receiver->local_port());
  const auto with_first = [](std::int32_t id) {
    auto ids = mvn_body();
    ids.front() = id;
    return ids;
  };
  auto without_l3 = mvn_body();
  without_l3.erase(without_l3.begin() + 2);
  const std::vector<std::pair<std::vector<std::int32_t>, std::string>> no_poses = {
      {{}, "no segment 1 (root) among its 0 segments"},
      {std::vector<std::int32_t>(23, 1), "segment 1 given twice"},
      {with_first(-1), "segment id -1 outside 1..67"},
      {with_first(0), "segment id 0 outside 1..67"},
      {with_first(99999), "segment id 99999 outside 1..67"},
      {with_first(std::numeric_limits<std::int32_t>::max()), "segment id 2147483647 outside 1..67"},
      {without_l3, "no segment 3 (lowerback) among its 22 segments"},
  };
  const std::string peer = "MVN 127.0.0.1:" + std::to_string(receiver->local_port());
  std::uint32_t sample = 0;
  for (const auto& [ids, why] : no_poses) {
    SCOPED_TRACE(why);
    for (const auto& d : mvn_segments(sample, ids)) socket.send_to(asio::buffer(d), to);
    ASSERT_TRUE(eventually([&] { return receiver->counts().rejected == sample + 1; }));
    EXPECT_EQ(receiver->status().last_error,
              peer + ": sample " + std::to_string(sample) + " from 127.0.0.1 rejected: " + why);
    ++sample;
  }
  auto with_prop = mvn_body();
  with_prop.push_back(24);  // a prop: a segment MVN has, which the mapping leaves out
  for (const auto& ids : {mvn_body(), with_prop})
    for (const auto& d : mvn_segments(sample++, ids)) socket.send_to(asio::buffer(d), to);
  EXPECT_TRUE(eventually([&] { return frames.load() == 2; }));
  receiver->stop();
  EXPECT_EQ(receiver->counts().rejected, std::ssize(no_poses));
}

// Datagrams of character 1 only, or samples whose last datagram never came, ended a run with "0
// frames", "0 rejected" and no hint. They are counted, and the receiver says why no frame came.
TEST(LiveNetwork, MvnDatagramsThatMadeNoFrameAreCountedAndExplained) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto receiver =
      drivers::make_mvn_receiver(read_asf(asf_path()), drivers::MvnMapping::mvn, {});
  receiver->start([](const Frame&) {});
  asio::io_context io;
  udp::socket socket(io, udp::v4());
  const udp::endpoint to(asio::ip::make_address("127.0.0.1"), receiver->local_port());
  for (std::uint32_t sample = 0; sample < 5; ++sample)
    socket.send_to(asio::buffer(mvn_segments(sample, mvn_body(), 1).front()), to);
  for (std::uint32_t sample = 5; sample < 9; ++sample)  // the first of two datagrams only
    socket.send_to(asio::buffer(mvn_segments(sample, mvn_body(), 0, 12).front()), to);
  ASSERT_TRUE(eventually([&] { return receiver->counts().packets == 9; }));
  receiver->stop();
  const drivers::PacketCounts counts = receiver->counts();
  EXPECT_EQ(counts.other_characters, 5);
  EXPECT_EQ(counts.incomplete, 4);
  EXPECT_EQ(counts.rejected, 0);
  EXPECT_EQ(receiver->status().frames, 0);
  EXPECT_NE(receiver->diagnostics().find(
                ", 5 of other characters (only character 0 is followed), 4 incomplete samples"),
            std::string::npos)
      << receiver->diagnostics();
  EXPECT_EQ(receiver->why_no_frames(),
            "MVN 127.0.0.1:" + std::to_string(receiver->local_port()) +
                ": 9 datagrams arrived, none of them completing a pose of character 0");
}

// A run that received no frame exited 0 ("0 packets"): nothing was captured, and it looked like
// success. It fails, naming where it listened and what came there.
TEST(LiveNetwork, AnMvnRunThatCapturedNothingFailsNamingWhereItListened) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  {
    MvnLive mvn({"--duration", "1"}, "net_nothing");
    ASSERT_FALSE(mvn.port.empty()) << mvn.live.err();
    EXPECT_FALSE(mvn.live.wait(30s));
    EXPECT_EQ(mvn.live.exit_code(), 1) << mvn.live.err();
    EXPECT_NE(mvn.live.err().find("live: nothing captured: MVN 127.0.0.1:" + mvn.port +
                                  ": no datagram arrived\n"),
              std::string::npos)
        << mvn.live.err();
  }
  MvnLive mvn({"--duration", "2"}, "net_other_character");
  ASSERT_FALSE(mvn.port.empty()) << mvn.live.err();
  std::vector<std::int32_t> bones(31);  // the skeleton mapping: one segment per ASF bone
  std::iota(bones.begin(), bones.end(), 1);
  for (std::uint32_t sample = 0; sample < 30; ++sample) mvn.send(mvn_segments(sample, bones, 1));
  EXPECT_FALSE(mvn.live.wait(30s));
  EXPECT_EQ(mvn.live.exit_code(), 1) << mvn.live.err();
  const std::string err = mvn.live.err();
  EXPECT_NE(err.find("30 packets; 0 lost, 0 late, 0 duplicate, 0 rejected, 30 of other "
                     "characters (only character 0 is followed)"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("nothing captured: MVN 127.0.0.1:" + mvn.port +
                     ": 30 datagrams arrived, none of them completing a pose of character 0"),
            std::string::npos)
      << err;
}

// An MVN sender that stopped ended the take by --idle, with exit 0 and no word of whom it had
// waited for. --idle is how a take ends (exit 0); stderr says which sender went quiet, and when.
TEST(LiveNetwork, AnIdleEndNamesTheSenderThatWentQuiet) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto poses = take_poses(read_asf(asf_path()));
  MvnLive mvn({"--idle", "1", "--duration", "30"}, "net_idle");
  ASSERT_FALSE(mvn.port.empty()) << mvn.live.err();
  Pacer pacer;
  for (std::uint32_t f = 0; f < 30; ++f) {
    mvn.send(mvn_sample(poses[f], f));
    pacer.next();
  }
  ASSERT_TRUE(mvn.live.wait(30s)) << mvn.live.err();
  const std::string sender = std::to_string(mvn.socket.local_endpoint().port());
  const std::regex quiet("MVN 127\\.0\\.0\\.1:" + mvn.port + " \\(frames from 127\\.0\\.0\\.1:" +
                         sender + "\\) went quiet: no frame for [0-9.]+ s \\(--idle 1\\)\n");
  EXPECT_TRUE(std::regex_search(mvn.live.err(), quiet)) << mvn.live.err();
}

std::string trigger_packet(const std::string& element, const std::string& take, int id) {
  return R"(<?xml version="1.0" encoding="UTF-8" standalone="no" ?><)" + element +
         R"(><Name VALUE=")" + take +
         R"("/><DatabasePath VALUE="D:/db"/><Delay VALUE="0"/><PacketID VALUE=")" +
         std::to_string(id) + R"("/></)" + element + ">";
}

TEST(LiveNetwork, TakeTriggersSplitALiveStreamIntoNamedTakes) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton skeleton = read_asf(asf_path());
  const auto poses = take_poses(skeleton);
  const auto folder = std::filesystem::temp_directory_path() / "mocapseg_triggered";
  std::filesystem::remove_all(folder);
  Cli live(
      {"live", "--mvn", "127.0.0.1:0", "--mapping", "skeleton", "--asf", asf_path(), "--trigger",
       "127.0.0.1:0", "--out", folder.string(), "--clips", folder.string(), "--idle", "1.5",
       "--duration", "60"},
      "net_trigger");
  const std::string port = live.wait_for_stderr(std::regex("MVN on 127.0.0.1:(\\d+)"), 30s);
  const std::string trigger = live.wait_for_stderr(std::regex("triggers on 127.0.0.1:(\\d+)"), 30s);
  ASSERT_FALSE(port.empty() || trigger.empty()) << live.err();
  asio::io_context io;
  udp::socket socket(io, udp::v4());
  const auto address = asio::ip::make_address("127.0.0.1");
  const udp::endpoint frames_to(address, static_cast<std::uint16_t>(std::stoi(port)));
  const udp::endpoint triggers_to(address, static_cast<std::uint16_t>(std::stoi(trigger)));
  std::uint32_t sample = 0;
  const auto stream = [&](std::size_t from, std::size_t count) {
    Pacer pacer;
    for (std::size_t f = from; f < from + count; ++f, ++sample) {
      for (const auto& d : mvn_sample(poses[f], sample)) socket.send_to(asio::buffer(d), frames_to);
      pacer.next();
    }
  };
  stream(0, 50);  // before any take: not segmented
  int packet_id = 1;
  for (const std::string take : {"jacks", "twist"}) {
    const std::string start = trigger_packet("CaptureStart", take, packet_id++);
    socket.send_to(asio::buffer(start), triggers_to);
    socket.send_to(asio::buffer(start), triggers_to);  // senders repeat; a repeat is ignored
    ASSERT_FALSE(live.wait_for_stderr(std::regex("take (" + take + ") started"), 10s).empty());
    stream(take == "jacks" ? 0 : 900, 300);
    std::this_thread::sleep_for(500ms);  // the receiver has handed the last frame over
    socket.send_to(asio::buffer(trigger_packet("CaptureStop", take, packet_id++)), triggers_to);
    ASSERT_FALSE(live.wait_for_stderr(std::regex(take + ": (\\d+) frames"), 10s).empty());
  }
  ASSERT_TRUE(live.wait(60s)) << live.err();
  std::vector<nlohmann::json> ends;
  std::istringstream lines(live.out());
  for (std::string line; std::getline(lines, line);)
    if (const auto event = nlohmann::json::parse(line); event["type"] == "end")
      ends.push_back(event);
  ASSERT_EQ(ends.size(), 2u) << live.out();
  EXPECT_EQ(ends[0]["take"], "jacks");
  EXPECT_EQ(ends[1]["take"], "twist");
  for (const auto& end : ends) {
    EXPECT_EQ(end["frames"], 300);
    EXPECT_EQ(end["segments"].back()["end"], 299);  // each take starts again at frame 0
  }
  for (const std::string take : {"jacks", "twist"}) {
    EXPECT_TRUE(std::filesystem::exists(folder / (take + ".segments.json"))) << take;
    // Each take's clips hold its own 300 frames (its segments: one, 2.5 s being short).
    const Motion clip = read_amc((folder / (take + ".segment-0.amc")).string(), skeleton);
    EXPECT_EQ(clip.frames(), 300) << take;
  }
}

/// `mocapseg live --mvn` (MvnLive) with take triggers on a free loopback port, and a way to send
/// it trigger packets. `trigger_port` is empty when it never said where it listens.
struct TriggeredMvnLive : MvnLive {
  TriggeredMvnLive(std::vector<std::string> more, const std::string& name)
      : MvnLive(with_trigger(std::move(more)), name),
        trigger_port(live.wait_for_stderr(std::regex("triggers on 127.0.0.1:(\\d+)"), 30s)) {}
  static std::vector<std::string> with_trigger(std::vector<std::string> more) {
    more.insert(more.end(), {"--trigger", "127.0.0.1:0"});
    return more;
  }
  void trigger(const std::string& element, const std::string& take) {
    const udp::endpoint at(asio::ip::make_address("127.0.0.1"),
                           static_cast<std::uint16_t>(std::stoi(trigger_port)));
    socket.send_to(asio::buffer(trigger_packet(element, take, ++packet_id)), at);
  }
  /// Sends `frames` of the take's poses at 120 fps.
  void stream(const std::vector<std::vector<drivers::SegmentPose>>& poses, std::size_t frames) {
    Pacer pacer;
    for (std::size_t f = 0; f < frames; ++f, ++sample) {
      send(mvn_sample(poses[f], sample));
      pacer.next();
    }
  }

  std::string trigger_port;
  int packet_id = 0;
  std::uint32_t sample = 0;
};

/// Whether `text` appears `count` times on the command's stderr within `timeout`.
bool stderr_says(const Cli& cli, const std::string& text, std::size_t count,
                 std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  do {
    const std::string err = cli.err();
    std::size_t seen = 0;
    for (auto at = err.find(text); at != std::string::npos; at = err.find(text, at + 1)) ++seen;
    if (seen >= count) return true;
    std::this_thread::sleep_for(20ms);
  } while (std::chrono::steady_clock::now() < deadline);
  return false;
}

// A take's files are named after it: a name sent over the network must not write outside --out
// and --clips. The take goes on under a file name made of it, and the operator is told.
TEST(LiveNetwork, ATriggeredTakesNameCannotReachOutsideTheOutputFolders) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto poses = take_poses(read_asf(asf_path()));
  const auto folder = std::filesystem::temp_directory_path() / "mocapseg_trigger_names";
  const auto out = folder / "out";
  std::filesystem::remove_all(folder);
  const std::string absolute = (folder / "absolute").string();
  TriggeredMvnLive mvn({"--out", out.string(), "--clips", out.string(), "--idle", "1",
                        "--duration", "30"},
                       "net_trigger_names");
  ASSERT_FALSE(mvn.port.empty() || mvn.trigger_port.empty()) << mvn.live.err();
  std::size_t takes = 0;
  for (const std::string& take : {std::string("../escaped"), absolute}) {
    mvn.trigger("CaptureStart", take);
    ASSERT_TRUE(stderr_says(mvn.live, " started\n", ++takes, 10s)) << mvn.live.err();
    mvn.stream(poses, 60);
    std::this_thread::sleep_for(300ms);  // the receiver has handed the last frame over
    mvn.trigger("CaptureStop", take);
    ASSERT_TRUE(stderr_says(mvn.live, " dropped, ", takes, 10s)) << mvn.live.err();
  }
  ASSERT_TRUE(mvn.live.wait(30s)) << mvn.live.err();
  std::string absolute_name = absolute;
  std::replace(absolute_name.begin(), absolute_name.end(), '/', '_');
  std::vector<std::string> ends;
  std::istringstream lines(mvn.live.out());
  for (std::string line; std::getline(lines, line);)
    if (const auto event = nlohmann::json::parse(line); event["type"] == "end")
      ends.push_back(event["take"]);
  EXPECT_EQ(ends, (std::vector<std::string>{".._escaped", absolute_name}));
  for (const std::string& name : ends) {
    EXPECT_TRUE(std::filesystem::exists(out / (name + ".segments.json"))) << name;
    EXPECT_TRUE(std::filesystem::exists(out / (name + ".segment-0.amc"))) << name;
  }
  for (const auto& entry : std::filesystem::directory_iterator(folder))
    EXPECT_EQ(entry.path(), out) << "written outside --out";
  const std::regex named("take trigger from 127\\.0\\.0\\.1:\\d+: '\\.\\./escaped' ");
  EXPECT_TRUE(std::regex_search(mvn.live.err(), named)) << mvn.live.err();
}

// Stream parameters no take could start with are refused before listening, as without --trigger,
// not at the first CaptureStart of the shoot.
// Stream parameters no take could begin with fail the command before it listens, with or
// without take triggers (with them, the first take may begin long after the command started).
TEST(LiveNetwork, ALiveRefusesStreamParametersBeforeListening) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const auto expect_refused = [](const std::vector<std::string>& flags, const std::string& name,
                                 const std::string& reason, const std::string& not_before) {
    Cli live(MvnLive::arguments(flags), name);  // no port to wait for: it must not listen
    EXPECT_FALSE(live.wait(15s));
    EXPECT_EQ(live.exit_code(), 1) << live.err();
    EXPECT_NE(live.err().find(reason), std::string::npos) << live.err();
    EXPECT_EQ(live.err().find(not_before), std::string::npos) << live.err();
  };
  expect_refused({"--trigger", "127.0.0.1:0", "--method", "pca", "--duration", "20"},
                 "net_trigger_pca", "'pca' has no streaming form", "take triggers on");
  expect_refused({"--history", "100", "--duration", "20"}, "net_short_history",
                 "(--history) cannot hold", "listening for MVN");
}

/// The actor's ASF with a chain of 23 more bones off the head, 3 channels each: 131 channels,
/// more than a live frame holds (128), so no take can start with it.
std::string too_wide_asf() {
  std::string asf = read_file(asf_path());
  std::string bones, chain;
  for (int k = 0; k < 23; ++k) {
    const std::string name = "extra" + std::to_string(k);
    bones += "  begin\n    id " + std::to_string(31 + k) + "\n    name " + name +
             "\n    direction 0 1 0\n    length 1\n    axis 0 0 0 XYZ\n    dof rx ry rz\n"
             "  end\n";
    chain += "    " + (k == 0 ? std::string("head") : "extra" + std::to_string(k - 1)) + " " +
             name + "\n";
  }
  asf.insert(asf.find(":hierarchy"), bones);
  asf.insert(asf.rfind("end"), chain + "  ");
  const auto path = std::filesystem::temp_directory_path() / "mocapseg_too_wide.asf";
  std::ofstream(path) << asf;
  return path.string();
}

TEST(LiveNetwork, ATriggeredTakeThatCannotStartIsNamedAndFailsTheCommand) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string wide = too_wide_asf();
  ASSERT_EQ(read_asf(wide).channels, 131);
  Cli live({"live", "--mvn", "127.0.0.1:0", "--mapping", "skeleton", "--asf", wide, "--trigger",
            "127.0.0.1:0", "--duration", "3"},
           "net_trigger_wide");
  const std::string trigger = live.wait_for_stderr(std::regex("triggers on 127.0.0.1:(\\d+)"), 30s);
  ASSERT_FALSE(trigger.empty()) << live.err();
  asio::io_context io;
  udp::socket socket(io, udp::v4());
  socket.send_to(asio::buffer(trigger_packet("CaptureStart", "wide_01", 1)),
                 udp::endpoint(asio::ip::make_address("127.0.0.1"),
                               static_cast<std::uint16_t>(std::stoi(trigger))));
  EXPECT_FALSE(live.wait(20s));
  EXPECT_EQ(live.exit_code(), 1) << live.err();
  EXPECT_TRUE(std::regex_search(live.err(), std::regex("take wide_01 .*did not start: .*131 "
                                                       "channels")))
      << live.err();
}

/// A NatNet server on loopback: answers NAT_CONNECT and NAT_REQUEST_MODELDEF like Motive, with
/// a skeleton whose bones are named after the ASF's, then streams frames unicast to the client
/// (or to a multicast group).
class NatNetServer {
 public:
  NatNetServer(const Skeleton& skeleton, drivers::natnet::Version version, bool multicast = false,
               std::uint16_t data_port = 0)
      : skeleton_(skeleton),
        version_(version),
        socket_(io_, udp::endpoint(asio::ip::make_address("127.0.0.1"), 0)) {
    info_.application = "test server";
    info_.natnet = version;
    info_.multicast = multicast;
    info_.data_port = data_port;
  }

  [[nodiscard]] std::uint16_t port() const { return socket_.local_endpoint().port(); }

  /// Answers requests until the client has connected and asked for the models; false on timeout.
  bool handshake(std::chrono::seconds timeout) {
    socket_.non_blocking(true);
    bool connected = false, described = false;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::vector<std::uint8_t> buffer(65536);
    while (!(connected && described) && std::chrono::steady_clock::now() < deadline) {
      boost::system::error_code ec;
      const std::size_t n = socket_.receive_from(asio::buffer(buffer), client_, 0, ec);
      if (ec) {
        std::this_thread::sleep_for(5ms);
        continue;
      }
      const int id = drivers::natnet::message_id({buffer.data(), n});
      if (id == drivers::natnet::kConnect) {
        socket_.send_to(asio::buffer(drivers::natnet::encode_server_info(info_)), client_);
        connected = true;
      } else if (id == drivers::natnet::kRequestModelDef && connected) {
        socket_.send_to(asio::buffer(drivers::natnet::encode_model_definitions(models(), version_)),
                        client_);
        described = true;
      }
    }
    return connected && described;
  }

  /// Streams the poses at 120 fps, frame f numbered `number(f)`.
  void stream(
      const std::vector<std::vector<drivers::SegmentPose>>& poses,
      const std::function<std::int32_t(std::size_t)>& number = [](std::size_t f) {
        return static_cast<std::int32_t>(f) + 5000;
      }) {
    udp::endpoint to = client_;
    if (info_.multicast) {
      socket_.set_option(asio::ip::multicast::outbound_interface(asio::ip::address_v4::loopback()));
      socket_.set_option(asio::ip::multicast::enable_loopback(true));
      to = udp::endpoint(asio::ip::make_address_v4(info_.multicast_group), info_.data_port);
    }
    drivers::natnet::FrameOfData frame;
    frame.skeletons.push_back({kSkeletonId, 0, skeleton_.bones.size()});
    Pacer pacer;
    for (std::size_t f = 0; f < poses.size(); ++f) {
      frame.frame = number(f);
      frame.bones.clear();
      for (std::size_t b = 0; b < poses[f].size(); ++b) {
        const Eigen::Quaterniond& q = poses[f][b].orientation;
        frame.bones.push_back({kSkeletonId << 16 | static_cast<std::int32_t>(b + 1),
                               float3(poses[f][b].position),
                               {static_cast<float>(q.x()), static_cast<float>(q.y()),
                                static_cast<float>(q.z()), static_cast<float>(q.w())},
                               0,
                               true});
      }
      socket_.send_to(asio::buffer(drivers::natnet::encode_frame(frame, version_)), to);
      pacer.next();
    }
  }

 private:
  static constexpr std::int32_t kSkeletonId = 1;

  [[nodiscard]] drivers::natnet::ModelDefinitions models() const {
    drivers::natnet::ModelDefinitions models;
    drivers::natnet::SkeletonDescription actor{"Actor", kSkeletonId, {}};
    for (std::size_t b = 0; b < skeleton_.bones.size(); ++b)
      actor.bones.push_back({skeleton_.bones[b].name,
                             static_cast<std::int32_t>(b + 1),
                             skeleton_.bones[b].parent + 1,
                             {0, 0, 0}});
    models.skeletons.push_back(actor);
    return models;
  }

  const Skeleton& skeleton_;
  drivers::natnet::Version version_;
  drivers::natnet::ServerInfo info_;
  asio::io_context io_;
  udp::socket socket_;
  udp::endpoint client_;
};

void expect_natnet_live_matches_replay(drivers::natnet::Version version, const std::string& name) {
  const Skeleton skeleton = read_asf(asf_path());
  const auto poses = take_poses(skeleton);
  NatNetServer server(skeleton, version);
  Cli live({"live", "--natnet", "127.0.0.1:" + std::to_string(server.port()), "--asf", asf_path(),
            "--idle", "1.5", "--duration", "60"},
           name);
  ASSERT_TRUE(server.handshake(30s)) << live.err();
  server.stream(poses);
  ASSERT_TRUE(live.wait(60s)) << live.err();
  const auto streamed = last_line(live.out());
  ASSERT_EQ(streamed["type"], "end") << live.out();
  EXPECT_EQ(streamed["frames"], kFrames);
  EXPECT_EQ(streamed["segments"], replay_segments()["segments"]);
  EXPECT_NE(live.err().find(" 0 lost, 0 late, 0 duplicate, 0 rejected"), std::string::npos)
      << live.err();
}

TEST(LiveNetwork, NatNet3UnicastEndsWithReplaysSegmentation) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  expect_natnet_live_matches_replay({3, 1, 0, 0}, "net_natnet3");
}

TEST(LiveNetwork, NatNet41UnicastEndsWithReplaysSegmentation) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  expect_natnet_live_matches_replay({4, 1, 0, 0}, "net_natnet41");
}

// A bone whose streamed position is not finite is left out (it follows its parent) and named in
// last_error; every frame still arrives, with finite channels.
TEST(LiveNetwork, NatNetNonFinitePositionIsLeftOutAndNamed) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton skeleton = read_asf(asf_path());
  auto poses = take_poses(skeleton);
  poses.resize(60);
  for (int f = 20; f < 30; ++f)
    poses[static_cast<std::size_t>(f)][5].position.x() = std::numeric_limits<double>::quiet_NaN();
  NatNetServer server(skeleton, {4, 1, 0, 0});
  drivers::ReceiverOptions options;
  options.port = server.port();
  const auto receiver = drivers::make_natnet_receiver(skeleton, options);
  std::atomic<int> frames{0}, non_finite{0};
  receiver->start([&](const Frame& frame) {
    for (int c = 0; c < skeleton.channels; ++c)
      if (!std::isfinite(frame.channels[c])) ++non_finite;
    ++frames;
  });
  ASSERT_TRUE(server.handshake(10s));
  server.stream(poses);
  std::this_thread::sleep_for(200ms);
  receiver->stop();
  EXPECT_EQ(frames.load(), 60) << receiver->status().last_error;
  EXPECT_EQ(non_finite.load(), 0);
  EXPECT_NE(receiver->status().last_error.find("segment 6 has a non-finite position"),
            std::string::npos)
      << receiver->status().last_error;
}

// A frame number that jumped by two billion was counted as two billion lost frames. A jump
// further than an hour of frames is a restarted (or corrupt) count, as one far back is.
TEST(LiveNetwork, NatNetFrameNumberJumpIsARestartNotBillionsLost) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton skeleton = read_asf(asf_path());
  auto poses = take_poses(skeleton);
  poses.resize(40);
  NatNetServer server(skeleton, {4, 1, 0, 0});
  drivers::ReceiverOptions options;
  options.port = server.port();
  const auto receiver = drivers::make_natnet_receiver(skeleton, options);
  std::atomic<int> frames{0};
  receiver->start([&](const Frame&) { ++frames; });
  ASSERT_TRUE(server.handshake(10s));
  server.stream(poses, [](std::size_t f) {
    return static_cast<std::int32_t>(f) + (f < 20 ? 5000 : 2'000'000'000);
  });
  EXPECT_TRUE(eventually([&] { return frames.load() == 40; })) << receiver->status().last_error;
  receiver->stop();
  EXPECT_EQ(receiver->status().dropped, 0);
}

// Bytes that are no NatNet message, in reply to NAT_CONNECT, were passed over as "other
// traffic": never counted, never named. They are rejected with the reason and the sender.
TEST(LiveNetwork, NatNetRepliesThatAreNoNatNetMessagesAreRejected) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  asio::io_context io;
  udp::socket server(io, udp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
  server.non_blocking(true);
  drivers::ReceiverOptions options;
  options.port = server.local_endpoint().port();
  const auto receiver = drivers::make_natnet_receiver(read_asf(asf_path()), options);
  receiver->start([](const Frame&) {});
  std::vector<std::uint8_t> request(65536);
  udp::endpoint client;
  ASSERT_TRUE(eventually([&] {
    boost::system::error_code ec;
    const std::size_t n = server.receive_from(asio::buffer(request), client, 0, ec);
    return !ec && drivers::natnet::message_id({request.data(), n}) == drivers::natnet::kConnect;
  }));
  const std::vector<std::pair<std::vector<std::uint8_t>, std::string>> replies = {
      {{0x01}, "shorter than the 4-byte NatNet header"},
      {{0x34, 0x12, 0x02, 0x00, 0xab, 0xcd}, "a message id NatNet does not define"},
      {{0x01, 0x00, 0xff, 0x00, 0x00}, "header's payload size differs from the datagram's"},
  };
  const std::string peer = "NatNet server 127.0.0.1:" + std::to_string(options.port);
  std::int64_t sent = 0;
  for (const auto& [bytes, why] : replies) {
    server.send_to(asio::buffer(bytes), client);
    ASSERT_TRUE(eventually([&] { return receiver->counts().rejected == sent + 1; })) << why;
    EXPECT_EQ(receiver->status().last_error, peer + ": packet of " + std::to_string(bytes.size()) +
                                                 " bytes from 127.0.0.1 rejected: " + why);
    ++sent;
  }
  receiver->stop();
  EXPECT_TRUE(std::regex_search(
      receiver->why_no_frames(),
      std::regex(": 3 packets came, none a server info this client can use \\(\\d+ NAT_CONNECT "
                 "sent\\)$")))
      << receiver->why_no_frames();
}

// A NatNet server that never answered ended `live --natnet ... --duration 4` with exit 0, "0
// packets" and no word of the server. Nothing was captured: the run fails and says so.
TEST(LiveNetwork, ANatNetServerThatNeverAnswersFailsTheRunNamingIt) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  asio::io_context io;
  const udp::socket silent(io, udp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
  const std::string port = std::to_string(silent.local_endpoint().port());
  Cli live({"live", "--natnet", "127.0.0.1:" + port, "--asf", asf_path(), "--duration", "1.5"},
           "net_natnet_silent");
  EXPECT_FALSE(live.wait(30s));
  EXPECT_EQ(live.exit_code(), 1) << live.err();
  EXPECT_TRUE(std::regex_search(
      live.err(), std::regex("live: nothing captured: NatNet server 127\\.0\\.0\\.1:" + port +
                             ": never answered \\(\\d+ NAT_CONNECT sent\\)\n")))
      << live.err();
}

/// Whether this host delivers multicast on loopback (containers often do not route it).
bool loopback_multicast_works(std::uint16_t port) {
  try {
    asio::io_context io;
    udp::socket in(io, udp::v4());
    in.set_option(udp::socket::reuse_address(true));
    in.bind(udp::endpoint(asio::ip::address_v4::any(), port));
    const auto group = asio::ip::make_address_v4("239.255.42.99");
    in.set_option(asio::ip::multicast::join_group(group, asio::ip::address_v4::loopback()));
    udp::socket out(io, udp::v4());
    out.set_option(asio::ip::multicast::outbound_interface(asio::ip::address_v4::loopback()));
    out.send_to(asio::buffer("probe", 5), udp::endpoint(group, port));
    std::this_thread::sleep_for(100ms);
    return in.available() > 0;
  } catch (const std::exception&) {
    return false;
  }
}

std::uint16_t free_udp_port() {
  asio::io_context io;
  udp::socket probe(io, udp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
  return probe.local_endpoint().port();
}

TEST(LiveNetwork, NatNetMulticastFramesMapBackOntoTheTake) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::uint16_t data_port = free_udp_port();
  if (!loopback_multicast_works(data_port)) GTEST_SKIP() << "no multicast on loopback here";
  const Skeleton skeleton = read_asf(asf_path());
  auto poses = take_poses(skeleton);
  poses.resize(120);
  NatNetServer server(skeleton, {4, 1, 0, 0}, true, data_port);
  drivers::ReceiverOptions options;
  options.port = server.port();
  const auto receiver = drivers::make_natnet_receiver(skeleton, options);
  const Kinematics kinematics(skeleton);
  JointPositions got(3, kinematics.joints());
  double worst = 0;
  receiver->start([&](const Frame& frame) {
    kinematics.pose(frame.channels, got);
    for (const auto& pose : poses) {  // the frame it came from: the nearest root position
      if ((pose[0].position - got.col(0)).norm() > 1e-5) continue;
      for (Eigen::Index j = 0; j < got.cols(); ++j)
        worst = std::max(worst, (pose[static_cast<std::size_t>(j)].position - got.col(j)).norm());
      return;
    }
    worst = 1;  // matches no frame sent
  });
  ASSERT_TRUE(server.handshake(10s));
  std::thread sender([&] { server.stream(poses); });
  sender.join();
  std::this_thread::sleep_for(200ms);
  receiver->stop();
  EXPECT_GE(receiver->status().frames, 50) << receiver->status().last_error;
  EXPECT_LT(worst, 1e-5);
}

}  // namespace
}  // namespace mocapseg
