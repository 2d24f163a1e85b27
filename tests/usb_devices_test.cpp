// USB discovery through the real libusb: this machine and CI have no USB bus, so "none" is the
// answer to expect, and it must come back as an empty list, not an error.
#include "mocapseg/drivers/usb_devices.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "cli_process.hpp"
#include "data_paths.hpp"

namespace mocapseg::drivers {
namespace {

TEST(UsbDevices, ParsesHexadecimalVendorAndProduct) {
  const UsbId id = parse_usb_id("1d6b:0002");
  EXPECT_EQ(id.vendor, 0x1d6b);
  EXPECT_EQ(id.product, 0x0002);
  EXPECT_EQ(parse_usb_id("ABCD:1").product, 1);
}

TEST(UsbDevices, RejectsMalformedIdsNamingThem) {
  for (const char* bad : {"", "1234", "12345:1", "xyz:0001", "1234:", "1234:0001:9"}) {
    try {
      (void)parse_usb_id(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("'") + bad + "'"), std::string::npos);
    }
  }
}

TEST(UsbDevices, AFilterNoDeviceHasGivesAnEmptyList) {
  // 0xffff:0xfffe is reserved by no vendor: no machine has it.
  EXPECT_TRUE(list_usb_devices(UsbId{0xffff, 0xfffe}).empty());
}

TEST(UsbDevices, CliSaysClearlyWhenThereAreNoneAndExitsZero) {
  FILE* pipe = popen((std::string(MOCAPSEG_CLI) + " devices --usb ffff:fffe 2>&1").c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  char buffer[256];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) output += buffer;
  const int status = pclose(pipe);
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_EQ(output, "no USB devices found matching ffff:fffe\n");
}

// With the device absent, `mocapseg live --usb` keeps waiting for it (a device may be plugged in
// late) until --duration, then ends the take cleanly and says what it waited for.
TEST(UsbDevices, LiveWithoutTheDeviceWaitsThenEndsSayingWhatItWaitedFor) {
  MOCAPSEG_REQUIRE_SHARED_DATA();  // the features need a CMU skeleton's bones
  testing::Cli live({"live", "--usb", "ffff:fffe", "--asf", testing::data_path("cmu/13.asf"),
                     "--duration", "0.5"},
                    "usb_absent");
  ASSERT_TRUE(live.wait(std::chrono::seconds(60))) << live.err();
  const nlohmann::json end = testing::last_line(live.out());
  EXPECT_EQ(end["type"], "end") << live.out();
  EXPECT_EQ(end["frames"], 0);
  EXPECT_NE(live.err().find("last problem: no device ffff:fffe; waiting for it"), std::string::npos)
      << live.err();
}

TEST(UsbDevices, LiveTakesOneSourceOnly) {
  testing::Cli live({"live", "--usb", "ffff:fffe", "--mvn", "127.0.0.1:0", "--asf",
                     std::string(MOCAPSEG_SOURCE_DIR) + "/fuzz/corpus/asf/valid_fuzz_skeleton.asf"},
                    "usb_and_mvn");
  EXPECT_FALSE(live.wait(std::chrono::seconds(60)));
  EXPECT_NE(live.err().find("--usb excludes --mvn"), std::string::npos) << live.err();
}

}  // namespace
}  // namespace mocapseg::drivers
