// A capture device on USB as a FrameSource: libusb-1.0, one event thread ("mocapseg-usb") that
// keeps several asynchronous bulk or interrupt IN transfers in flight, decodes what they bring
// (docs/usb-protocol.md) and hands each frame to the callback.
//
// The device may come and go. With none present the source keeps running, disconnected, saying
// "no device VID:PID" in last_error, and opens the device when it appears. A transfer ending in
// LIBUSB_TRANSFER_NO_DEVICE (an unplug) cancels the others, closes the device and tries again
// with exponential backoff (reconnect_min doubling up to reconnect_max); a libusb hotplug arrival
// for the VID:PID (where the platform has hotplug) retries at once, so the backoff bounds only
// how long a missed event can delay the reconnect.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

#include "mocapseg/acclaim.hpp"
#include "mocapseg/drivers/usb_devices.hpp"
#include "mocapseg/drivers/usb_protocol.hpp"
#include "mocapseg/frame_source.hpp"
#include "mocapseg/source_thread.hpp"

struct libusb_context;

namespace mocapseg::drivers {

class UsbSession;

struct UsbSourceOptions {
  UsbId id;             ///< the device's vendor:product
  std::string serial;   ///< empty: the first device with `id`; else its iSerialNumber string
  int interface_number = 0;  ///< the interface to claim
  /// IN endpoint address (0x81 ..); 0: the interface's first bulk or interrupt IN endpoint.
  int endpoint = 0;
  int transfers = 4;  ///< asynchronous transfers kept in flight, 1 .. 64
  /// Bytes per transfer; 0: one packet rounded up to the endpoint's max packet size, so a
  /// transfer holds about one frame even from a device that never sends a short packet.
  int transfer_bytes = 0;
  std::chrono::milliseconds reconnect_min{100};   ///< first retry after a loss or a failure
  std::chrono::milliseconds reconnect_max{5000};  ///< the doubling stops here
  bool hotplug = true;  ///< retry on libusb hotplug arrivals, where libusb has them
};

/// Everything the source counted since start(), for diagnostics beyond SourceStatus.
struct UsbSourceCounters {
  UsbDecoderCounters decoder;        ///< bad CRCs, garbage, gaps... over every connection
  std::int64_t connections = 0;      ///< successful opens (1 + reconnects)
  std::int64_t transfer_errors = 0;  ///< transfers that ended in stall, overflow or error
};

/// SourceStatus: running while the event thread lives; connected while the device is open and
/// its transfers are in flight; frames = callbacks returned; dropped = sequence numbers skipped
/// (bad-CRC packets among them); last_error names the device and what went wrong ("no device
/// 1209:0001; waiting for it", "device 1209:0001 disconnected; ...", a failed claim), and is
/// cleared when the device is (re)opened.
class UsbFrameSource final : public FrameSource {
 public:
  /// Throws std::invalid_argument for options out of range or a skeleton without channels (or
  /// more than kUsbFrameMaxChannels).
  UsbFrameSource(Skeleton skeleton, UsbSourceOptions options);
  ~UsbFrameSource() override;  ///< stop()s a running source

  UsbFrameSource(const UsbFrameSource&) = delete;
  UsbFrameSource& operator=(const UsbFrameSource&) = delete;

  /// Starts the event thread; frames carry the channels of skeleton() (valid during the call),
  /// Frame::number = the packet's sequence number, Frame::timestamp = steady_seconds() when its
  /// transfer completed (the device's clock, in the packet, is not the host's). Returns at once
  /// whether or not the device is there. An exception from the callback, or libusb failing to
  /// start, ends the thread and is reported by status().
  /// Throws std::logic_error when already running.
  void start(Callback callback) override;
  /// Cancels the transfers, waits for their callbacks, closes the device and joins the thread.
  /// Called from the callback it only asks.
  void stop() override;
  /// Joins the thread once it ended by itself (a fatal error); no-op from the callback.
  void wait() override;

  [[nodiscard]] SourceStatus status() const override;
  [[nodiscard]] UsbSourceCounters counters() const;
  /// The counters as one line: connections, bad CRC, bad header, bad values, duplicate, late,
  /// garbage bytes, transfer errors.
  [[nodiscard]] std::string diagnostics() const override;
  [[nodiscard]] const Skeleton& skeleton() const override { return skeleton_; }
  [[nodiscard]] const UsbSourceOptions& options() const { return options_; }

 private:
  friend class UsbSession;  // the event thread's libusb state (usb_source.cpp)

  /// The event thread's view of the source: what it publishes and what it is asked.
  struct Shared {
    std::atomic<bool> stop_requested{false};
    std::atomic<bool> connected{false};
    std::atomic<std::int64_t> frames{0};
    mutable std::mutex mutex;  // guards the members below
    UsbSourceCounters counters;
    std::string last_error;
    libusb_context* context = nullptr;  // set while libusb runs, for stop() to wake it
  };

  void run(const Callback& callback) noexcept;

  Skeleton skeleton_;
  UsbSourceOptions options_;
  Shared shared_;
  SourceThread thread_;  // last: it goes first, joined, before what its thread uses
};

}  // namespace mocapseg::drivers
