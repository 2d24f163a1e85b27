// USB device discovery through libusb-1.0: which capture devices are plugged in.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace mocapseg::drivers {

/// A USB vendor:product pair, as written on the command line ("1234:abcd", hexadecimal).
struct UsbId {
  std::uint16_t vendor = 0;
  std::uint16_t product = 0;
};

/// Parses "VID:PID" (hexadecimal, 1 to 4 digits each); throws std::invalid_argument naming the
/// text when it is not of that form.
[[nodiscard]] UsbId parse_usb_id(const std::string& text);

struct UsbDeviceInfo {
  UsbId id;
  int bus = 0;
  int address = 0;
};

/// Every USB device libusb can see, or only those matching `filter`. A machine without a USB bus
/// (or without permission to enumerate it) has none: that is an empty list, not an error.
/// Throws std::runtime_error when libusb itself cannot start, with libusb's reason.
[[nodiscard]] std::vector<UsbDeviceInfo> list_usb_devices(std::optional<UsbId> filter);

}  // namespace mocapseg::drivers
