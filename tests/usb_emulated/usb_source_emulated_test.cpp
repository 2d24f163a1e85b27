// UsbFrameSource through the real libusb against an emulated device. umockdev's preload library
// (this binary re-executes itself under it) gives libusb a testbed sysfs, /dev and udev: the
// device is described by tests/data/usb/mocapseg-imu.umockdev, and what it sends is a usbmon
// capture that umockdev replays for libusb's usbfs ioctls (submit, reap, discard). The capture
// is written here from the protocol encoder, so every decoded pose can be compared with what was
// encoded. Hotplug is the testbed removing and re-adding the device with its uevents.
//
// Why a capture (pcap) and not an .ioctl script: umockdev's ioctl-tree replay holds one
// submitted URB at a time (it asserts on a second), while the driver keeps several in flight;
// its pcap replay keeps any number and completes them in the captured order.
#include <gtest/gtest.h>
#include <umockdev.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "../../fuzz/fuzz_skeleton.hpp"
#include "../cli_process.hpp"
#include "../data_paths.hpp"
#include "mocapseg/acclaim.hpp"
#include "mocapseg/drivers/usb_protocol.hpp"
#include "mocapseg/drivers/usb_source.hpp"

namespace mocapseg::drivers {
namespace {

namespace fs = std::filesystem;

constexpr const char* kSysfsPath = "/sys/devices/pci0000:00/0000:00:14.0/usb1/1-1";
constexpr int kTransfers = 4;
constexpr int kTransferBytes = 512;

std::string device_description() {
  return std::string(MOCAPSEG_SOURCE_DIR) + "/tests/data/usb/mocapseg-imu.umockdev";
}

/// What the emulated device does, as the usbmon capture (pcap, LINKTYPE_USB_LINUX_MMAPPED) of a
/// driver keeping kTransfers bulk IN transfers on endpoint 0x81 of bus 1, device 2.
class DeviceScript {
 public:
  DeviceScript() { open_transfers(); }

  /// One transfer completing with `bytes`, then the driver resubmitting it.
  void send(const std::vector<std::uint8_t>& bytes) {
    const std::uint64_t id = in_flight_.front();
    in_flight_.pop_front();
    record('C', id, 0, bytes);
    submit();
  }
  /// Every transfer in flight ends as the kernel ends them on an unplug.
  void unplug() {
    for (const std::uint64_t id : in_flight_) record('C', id, -ESHUTDOWN, {});
    in_flight_.clear();
  }
  /// The transfers a reopened device gets.
  void open_transfers() {
    for (int i = 0; i < kTransfers; ++i) submit();
  }

  void save(const fs::path& path) const {
    FILE* file = std::fopen(path.c_str(), "wb");
    ASSERT_NE(file, nullptr) << path;
    const std::uint32_t header[6] = {0xA1B2C3D4u, 0x00040002u, 0, 0, 65535, 220};
    std::fwrite(header, sizeof header, 1, file);
    std::fwrite(records_.data(), 1, records_.size(), file);
    std::fclose(file);
  }

 private:
  struct UsbmonHeader {  // linux/usb/usbmon mmapped header, host byte order
    std::uint64_t id;
    std::uint8_t event, transfer_type, endpoint, device;
    std::uint16_t bus;
    std::int8_t setup_flag, data_flag;
    std::int64_t seconds;
    std::int32_t microseconds, status;
    std::uint32_t urb_length, data_length;
    std::uint8_t setup[8];
    std::int32_t interval, start_frame;
    std::uint32_t transfer_flags, descriptors;
  };
  static_assert(sizeof(UsbmonHeader) == 64);

  void submit() {
    in_flight_.push_back(next_id_);
    record('S', next_id_++, -EINPROGRESS, {});
  }

  void record(char event, std::uint64_t id, int status, const std::vector<std::uint8_t>& data) {
    UsbmonHeader header{};
    header.id = id;
    header.event = static_cast<std::uint8_t>(event);
    header.transfer_type = 3;  // bulk
    header.endpoint = 0x81;
    header.device = 2;
    header.bus = 1;
    header.setup_flag = '-';
    header.data_flag = data.empty() ? '<' : 0;
    header.microseconds = static_cast<std::int32_t>(records_.size() % 1000000);
    header.status = status;
    header.urb_length = event == 'S' ? kTransferBytes : static_cast<std::uint32_t>(data.size());
    header.data_length = static_cast<std::uint32_t>(data.size());
    const auto length = static_cast<std::uint32_t>(sizeof header + data.size());
    const std::uint32_t record_header[4] = {1, 0, length, length};
    append(record_header, sizeof record_header);
    append(&header, sizeof header);
    append(data.data(), data.size());
  }

  void append(const void* bytes, std::size_t count) {
    const auto* first = static_cast<const std::uint8_t*>(bytes);
    records_.insert(records_.end(), first, first + count);
  }

  std::vector<std::uint8_t> records_;
  std::deque<std::uint64_t> in_flight_;
  std::uint64_t next_id_ = 1;
};

const Skeleton& skeleton() { return fuzz::fuzz_skeleton(); }

std::vector<float> pose(std::uint32_t sequence) {
  std::vector<float> channels(static_cast<std::size_t>(skeleton().channels));
  for (std::size_t c = 0; c < channels.size(); ++c)
    channels[c] = static_cast<float>(sequence) * 0.25f - static_cast<float>(c) * 1.5f;
  return channels;
}

std::vector<std::uint8_t> packet(std::uint32_t sequence) {
  std::vector<std::uint8_t> bytes;
  encode_usb_frame(sequence, 8333ull * sequence, pose(sequence), bytes);
  return bytes;
}

/// Polls `condition` until it holds, for at most 30 s (a bound for a loaded machine, not a
/// timing claim); returns whether it held.
bool eventually(const std::function<bool()>& condition) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!condition()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

/// The testbed: created before any libusb context, so libusb sees only the emulated bus.
class Testbed {
 public:
  Testbed() : testbed_(umockdev_testbed_new()) {}
  ~Testbed() { g_object_unref(testbed_); }
  Testbed(const Testbed&) = delete;
  Testbed& operator=(const Testbed&) = delete;

  void plug(const DeviceScript& script, const fs::path& capture) {
    GError* error = nullptr;
    ASSERT_TRUE(umockdev_testbed_add_from_file(testbed_, device_description().c_str(), &error))
        << (error != nullptr ? error->message : "");
    script.save(capture);
    ASSERT_TRUE(umockdev_testbed_load_pcap(testbed_, kSysfsPath, capture.c_str(), &error))
        << (error != nullptr ? error->message : "");
    // The testbed's worker thread creates the device's ioctl socket a little later; a device
    // opened before it exists gets umockdev's default handler, which answers no URB.
    ASSERT_TRUE(eventually([&] { return fs::exists(root() / "ioctl/dev/bus/usb/001/002"); }));
  }
  /// The device appears again, its usbfs replay going on where it was. (The testbed already
  /// announces a device it adds; the explicit uevent keeps this independent of that.)
  void replug_with_uevent() {
    GError* error = nullptr;
    ASSERT_TRUE(umockdev_testbed_add_from_file(testbed_, device_description().c_str(), &error));
    umockdev_testbed_uevent(testbed_, kSysfsPath, "add");
  }
  void remove_with_uevent() {
    umockdev_testbed_uevent(testbed_, kSysfsPath, "remove");
    umockdev_testbed_remove_device(testbed_, kSysfsPath);
  }
  [[nodiscard]] fs::path capture_path(const char* name) const { return root() / name; }

 private:
  [[nodiscard]] fs::path root() const {
    char* root = umockdev_testbed_get_root_dir(testbed_);
    const fs::path path = root;
    g_free(root);
    return path;
  }

  UMockdevTestbed* testbed_;
};

/// The frames a source hands out, kept for comparing after it stopped.
struct Collected {
  mutable std::mutex mutex;
  std::vector<int> numbers;
  std::vector<std::vector<double>> channels;
  std::vector<double> timestamps;
  double started = steady_seconds();

  FrameSource::Callback callback() {
    return [this](const Frame& frame) {
      const std::lock_guard lock(mutex);
      numbers.push_back(frame.number);
      channels.emplace_back(frame.channels, frame.channels + skeleton().channels);
      timestamps.push_back(frame.timestamp);
    };
  }
  void expect_poses(const std::vector<std::uint32_t>& sequences) const {
    const std::lock_guard lock(mutex);
    ASSERT_EQ(numbers.size(), sequences.size());
    for (std::size_t i = 0; i < sequences.size(); ++i) {
      EXPECT_EQ(numbers[i], static_cast<int>(sequences[i]));
      const std::vector<float> sent = pose(sequences[i]);
      EXPECT_EQ(channels[i], std::vector<double>(sent.begin(), sent.end()));
      // The host's clock at the transfer's completion: between start and now, in order.
      EXPECT_GE(timestamps[i], started);
      EXPECT_LE(timestamps[i], steady_seconds());
      if (i > 0) {
        EXPECT_GE(timestamps[i], timestamps[i - 1]);
      }
    }
  }
};

/// Waits for the source to have handed out `frames` frames while connected, then stops it.
void stop_after_frames(UsbFrameSource& source, std::int64_t frames) {
  EXPECT_TRUE(eventually([&] { return source.status().frames == frames; }))
      << source.status().last_error;
  EXPECT_TRUE(source.status().connected);
  source.stop();
}

UsbSourceOptions emulated_device(bool hotplug, std::chrono::milliseconds backoff) {
  UsbSourceOptions options;
  options.id = {0x1209, 0x0001};
  options.transfers = kTransfers;
  options.transfer_bytes = kTransferBytes;
  options.hotplug = hotplug;
  options.reconnect_min = options.reconnect_max = backoff;
  return options;
}

TEST(UsbEmulated, DecodesTheFramesOfSeveralTransfersInFlightCountingGapAndBadCrc) {
  Testbed testbed;
  DeviceScript script;
  for (const std::uint32_t s : {1u, 2u, 3u, 4u, 6u}) script.send(packet(s));  // 5 never sent
  auto corrupted = packet(7);
  corrupted[30] ^= 0x01;
  script.send(corrupted);
  std::vector<std::uint8_t> garbage_then_8 = {0xDE, 0xAD, 'M', 'C'};
  const auto eight = packet(8);
  garbage_then_8.insert(garbage_then_8.end(), eight.begin(), eight.end());
  script.send(garbage_then_8);
  auto nine_and_ten = packet(9);
  const auto ten = packet(10);
  nine_and_ten.insert(nine_and_ten.end(), ten.begin(), ten.end());
  script.send(nine_and_ten);
  const auto eleven = packet(11);  // split over two transfers
  script.send({eleven.begin(), eleven.begin() + 13});
  script.send({eleven.begin() + 13, eleven.end()});
  testbed.plug(script, testbed.capture_path("frames.pcap"));

  UsbFrameSource source(skeleton(), emulated_device(true, std::chrono::seconds(60)));
  Collected collected;
  source.start(collected.callback());
  stop_after_frames(source, 9);

  collected.expect_poses({1, 2, 3, 4, 6, 8, 9, 10, 11});
  const SourceStatus status = source.status();
  EXPECT_FALSE(status.running);
  EXPECT_FALSE(status.connected);
  EXPECT_EQ(status.dropped, 2);  // 5 (a gap) and 7 (its CRC)
  const UsbSourceCounters counters = source.counters();
  EXPECT_EQ(counters.decoder.bad_crc, 1);
  EXPECT_GE(counters.decoder.garbage_bytes, 4);
  EXPECT_EQ(counters.connections, 1);
}

// The script for both reconnect tests: three frames, an unplug, then the reopened device
// restarts its count at 101.
DeviceScript unplugged_midway() {
  DeviceScript script;
  for (const std::uint32_t s : {1u, 2u, 3u}) script.send(packet(s));
  script.unplug();
  script.open_transfers();
  for (const std::uint32_t s : {101u, 102u, 103u}) script.send(packet(s));
  return script;
}

TEST(UsbEmulated, ReconnectsWithBackoffAfterTheDeviceIsGone) {
  Testbed testbed;
  testbed.plug(unplugged_midway(), testbed.capture_path("unplug.pcap"));

  // No hotplug: only the backoff's polling can bring the device back.
  UsbFrameSource source(skeleton(), emulated_device(false, std::chrono::milliseconds(20)));
  Collected collected;
  source.start(collected.callback());
  stop_after_frames(source, 6);

  collected.expect_poses({1, 2, 3, 101, 102, 103});
  EXPECT_EQ(source.counters().connections, 2);
  EXPECT_EQ(source.status().dropped, 0);  // a new connection starts a new count
}

TEST(UsbEmulated, HotplugArrivalReconnectsAfterAnUnplug) {
  Testbed testbed;
  testbed.plug(unplugged_midway(), testbed.capture_path("hotplug.pcap"));

  // A backoff longer than the test: only the hotplug arrival can reconnect in time.
  UsbFrameSource source(skeleton(), emulated_device(true, std::chrono::minutes(10)));
  Collected collected;
  source.start(collected.callback());
  ASSERT_TRUE(eventually([&] {
    const SourceStatus status = source.status();
    return status.frames == 3 && !status.connected;
  })) << source.status().last_error;
  EXPECT_NE(source.status().last_error.find("1209:0001 disconnected"), std::string::npos)
      << source.status().last_error;

  testbed.remove_with_uevent();
  testbed.replug_with_uevent();
  stop_after_frames(source, 6);

  collected.expect_poses({1, 2, 3, 101, 102, 103});
  EXPECT_EQ(source.counters().connections, 2);
}

TEST(UsbEmulated, WaitsForAnAbsentDeviceAndOpensItWhenItArrives) {
  // The testbed announces a device as soon as it is in sysfs, before its usbfs replay is
  // attached; so the replay is attached first and the device removed, then the source starts.
  Testbed testbed;
  DeviceScript script;
  script.send(packet(42));
  testbed.plug(script, testbed.capture_path("arrival.pcap"));
  testbed.remove_with_uevent();

  UsbFrameSource source(skeleton(), emulated_device(true, std::chrono::minutes(10)));
  Collected collected;
  source.start(collected.callback());
  ASSERT_TRUE(eventually([&] {
    return source.status().last_error == "no device 1209:0001; waiting for it";
  })) << source.status().last_error;
  EXPECT_TRUE(source.status().running);
  EXPECT_FALSE(source.status().connected);

  testbed.replug_with_uevent();
  stop_after_frames(source, 1);
  collected.expect_poses({42});
}

// `mocapseg live --usb` end to end: the emulated device sends all of CMU 13_30 (2465 frames),
// and the live run ends with the segmentation `mocapseg replay` gives the same take. The
// channels go over USB as float32, which moves the features by less than 1e-5.
TEST(UsbEmulated, LiveUsbEndsWithReplaysSegmentation) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string asf = testing::data_path("cmu/13.asf");
  const std::string amc = testing::data_path("cmu/13_30.amc");
  const Skeleton take_skeleton = read_asf(asf);
  const Motion motion = read_amc(amc, take_skeleton);
  Testbed testbed;
  DeviceScript script;
  std::vector<float> channels(static_cast<std::size_t>(take_skeleton.channels));
  std::vector<std::uint8_t> bytes;
  for (int f = 0; f < motion.frames(); ++f) {
    for (std::size_t c = 0; c < channels.size(); ++c)
      channels[c] = static_cast<float>(motion.channels(f, static_cast<Eigen::Index>(c)));
    bytes.clear();
    encode_usb_frame(static_cast<std::uint32_t>(f), 8333ull * static_cast<std::uint64_t>(f),
                     channels, bytes);
    script.send(bytes);
  }
  testbed.plug(script, testbed.capture_path("13_30.pcap"));

  const std::chrono::seconds timeout(300);  // a bound for a loaded machine, not a timing claim
  testing::Cli replay({"replay", "--speed", "max", "--asf", asf, "--amc", amc}, "usb_replay");
  ASSERT_TRUE(replay.wait(timeout)) << replay.err();
  // Blocking on a full ring, so the result cannot depend on how fast umockdev replays.
  testing::Cli live({"live", "--usb", "1209:0001", "--asf", asf, "--usb-transfers",
                     std::to_string(kTransfers), "--usb-transfer-bytes",
                     std::to_string(kTransferBytes), "--overflow", "block", "--frames",
                     std::to_string(motion.frames()), "--duration", "240"},
                    "usb_live");
  ASSERT_TRUE(live.wait(timeout)) << live.err();

  const nlohmann::json streamed = testing::last_line(live.out());
  const nlohmann::json replayed = testing::last_line(replay.out());
  ASSERT_EQ(streamed["type"], "end") << live.out();
  EXPECT_EQ(streamed["frames"], motion.frames());
  EXPECT_EQ(streamed["dropped"], 0);
  ASSERT_GE(replayed["segments"].size(), 5u);  // boundaries worth comparing
  EXPECT_EQ(streamed["segments"], replayed["segments"]);
  EXPECT_NE(live.err().find("1 connections; 0 bad CRC"), std::string::npos) << live.err();
}

}  // namespace
}  // namespace mocapseg::drivers

// libusb must see the testbed from its first call, so the preload library has to be there at
// exec time: without it, run this binary again under it (what umockdev-wrapper does).
int main(int argc, char** argv) {
  const char* preload = std::getenv("LD_PRELOAD");
  if (preload == nullptr || std::strstr(preload, "libumockdev-preload") == nullptr) {
    const std::string value =
        std::string("libumockdev-preload.so.0") + (preload != nullptr ? std::string(":") + preload : "");
    setenv("LD_PRELOAD", value.c_str(), 1);
    execv("/proc/self/exe", argv);
    std::perror("cannot re-execute under libumockdev-preload");
    return 1;
  }
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
