#include "mocapseg/drivers/usb_devices.hpp"

#include <libusb.h>

#include <memory>
#include <regex>
#include <stdexcept>

namespace mocapseg::drivers {

UsbId parse_usb_id(const std::string& text) {
  static const std::regex pattern("([0-9a-fA-F]{1,4}):([0-9a-fA-F]{1,4})");
  std::smatch match;
  if (!std::regex_match(text, match, pattern))
    throw std::invalid_argument("expected a USB id VID:PID in hexadecimal (e.g. 1234:abcd), got '" +
                                text + "'");
  return {static_cast<std::uint16_t>(std::stoul(match[1].str(), nullptr, 16)),
          static_cast<std::uint16_t>(std::stoul(match[2].str(), nullptr, 16))};
}

std::vector<UsbDeviceInfo> list_usb_devices(std::optional<UsbId> filter) {
  libusb_context* raw_context = nullptr;
  if (const int error = libusb_init(&raw_context); error != 0)
    throw std::runtime_error(std::string("libusb cannot start: ") + libusb_strerror(error));
  const std::unique_ptr<libusb_context, void (*)(libusb_context*)> context(raw_context,
                                                                            libusb_exit);
  libusb_device** raw_list = nullptr;
  const ssize_t count = libusb_get_device_list(context.get(), &raw_list);
  std::vector<UsbDeviceInfo> devices;
  if (count < 0) return devices;  // no bus to enumerate (containers, CI): no devices
  const auto free_list = [](libusb_device** list) { libusb_free_device_list(list, 1); };
  const std::unique_ptr<libusb_device*, decltype(free_list)> list(raw_list, free_list);
  for (ssize_t i = 0; i < count; ++i) {
    libusb_device_descriptor descriptor{};
    if (libusb_get_device_descriptor(list.get()[i], &descriptor) != 0) continue;
    const UsbId id{descriptor.idVendor, descriptor.idProduct};
    if (filter && (filter->vendor != id.vendor || filter->product != id.product)) continue;
    devices.push_back({id, libusb_get_bus_number(list.get()[i]),
                       libusb_get_device_address(list.get()[i])});
  }
  return devices;
}

}  // namespace mocapseg::drivers
