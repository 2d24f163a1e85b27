// USB discovery through the real libusb: this machine and CI have no USB bus, so "none" is the
// answer to expect, and it must come back as an empty list, not an error.
#include "mocapseg/drivers/usb_devices.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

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

}  // namespace
}  // namespace mocapseg::drivers
