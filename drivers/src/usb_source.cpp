#include "mocapseg/drivers/usb_source.hpp"

#include <libusb.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <vector>

namespace mocapseg::drivers {

namespace {

using Clock = std::chrono::steady_clock;

// Longest sleep in libusb's event wait: bounds how late a backoff retry can be.
constexpr auto kEventWait = std::chrono::milliseconds(100);
// Transfers failing one after another (stall, error) mean the device is unusable: reopen it.
constexpr int kMaxConsecutiveErrors = 8;

std::string id_text(const UsbSourceOptions& options) {
  char text[16];
  std::snprintf(text, sizeof text, "%04x:%04x", options.id.vendor, options.id.product);
  std::string name = text;
  if (!options.serial.empty()) name += " (serial " + options.serial + ")";
  return name;
}

std::string libusb_text(int error) {
  return std::string(libusb_error_name(error)) + ", " + libusb_strerror(error);
}

struct DeviceListDeleter {
  void operator()(libusb_device** list) const { libusb_free_device_list(list, 1); }
};

struct ConfigDeleter {
  void operator()(libusb_config_descriptor* config) const {
    libusb_free_config_descriptor(config);
  }
};

struct Endpoint {
  unsigned char address = 0;
  unsigned char type = 0;  // LIBUSB_TRANSFER_TYPE_BULK or _INTERRUPT
  int max_packet = 0;
};

bool is_stream_in(const libusb_endpoint_descriptor& endpoint) {
  const int type = endpoint.bmAttributes & LIBUSB_TRANSFER_TYPE_MASK;
  return (endpoint.bEndpointAddress & LIBUSB_ENDPOINT_IN) != 0 &&
         (type == LIBUSB_TRANSFER_TYPE_BULK || type == LIBUSB_TRANSFER_TYPE_INTERRUPT);
}

/// The IN endpoint to read, from the device's active configuration; throws naming what is
/// missing.
Endpoint find_endpoint(libusb_device* device, const UsbSourceOptions& options,
                       const std::string& name) {
  libusb_config_descriptor* raw = nullptr;
  if (const int error = libusb_get_active_config_descriptor(device, &raw); error != 0)
    throw std::runtime_error(name + ": cannot read its configuration: " + libusb_text(error));
  const std::unique_ptr<libusb_config_descriptor, ConfigDeleter> config(raw);
  for (int i = 0; i < config->bNumInterfaces; ++i) {
    const libusb_interface& interface = config->interface[i];
    if (interface.num_altsetting < 1 ||
        interface.altsetting[0].bInterfaceNumber != options.interface_number)
      continue;
    const libusb_interface_descriptor& setting = interface.altsetting[0];
    for (int e = 0; e < setting.bNumEndpoints; ++e) {
      const libusb_endpoint_descriptor& endpoint = setting.endpoint[e];
      if (options.endpoint != 0 && endpoint.bEndpointAddress != options.endpoint) continue;
      if (!is_stream_in(endpoint))
        throw std::runtime_error(name + ": endpoint " + std::to_string(options.endpoint) +
                                 " is not a bulk or interrupt IN endpoint");
      return {endpoint.bEndpointAddress,
              static_cast<unsigned char>(endpoint.bmAttributes & LIBUSB_TRANSFER_TYPE_MASK),
              endpoint.wMaxPacketSize & 0x7FF};
    }
    throw std::runtime_error(name + ": interface " + std::to_string(options.interface_number) +
                             (options.endpoint != 0
                                  ? " has no endpoint " + std::to_string(options.endpoint)
                                  : " has no bulk or interrupt IN endpoint"));
  }
  throw std::runtime_error(name + ": no interface " + std::to_string(options.interface_number));
}

struct TransferDeleter {
  void operator()(libusb_transfer* transfer) const { libusb_free_transfer(transfer); }
};
using TransferPtr = std::unique_ptr<libusb_transfer, TransferDeleter>;

}  // namespace

/// The event thread's libusb state: context, hotplug registration, the open device and its
/// transfers. Lives on that thread's stack; every libusb call but the wake-up is made there.
class UsbSession {
 public:
  UsbSession(const Skeleton& skeleton, const UsbSourceOptions& options,
          UsbFrameSource::Shared& shared, const FrameSource::Callback& callback);
  ~UsbSession();
  UsbSession(const UsbSession&) = delete;
  UsbSession& operator=(const UsbSession&) = delete;

  void run();

 private:
  static void LIBUSB_CALL on_transfer(libusb_transfer* transfer);
  static int LIBUSB_CALL on_hotplug(libusb_context* context, libusb_device* device,
                                    libusb_hotplug_event event, void* self);

  void connect();
  void open_matching();
  [[nodiscard]] bool serial_matches(libusb_device_handle* handle, std::uint8_t index) const;
  void claim(libusb_device* device);
  void submit_all();
  void completed(libusb_transfer* transfer) noexcept;
  void deliver(const libusb_transfer& transfer);
  void resubmit(libusb_transfer* transfer) noexcept;
  void lose(const std::string& why) noexcept;
  void close_device() noexcept;
  void cancel_all() noexcept;
  void schedule_retry() noexcept;
  void report(const std::string& error) noexcept;
  void publish_counters() noexcept;
  void wait_events(Clock::duration longest);

  const Skeleton& skeleton_;
  const UsbSourceOptions& options_;
  UsbFrameSource::Shared& shared_;
  const FrameSource::Callback& callback_;
  const std::string name_;
  UsbFrameDecoder decoder_;

  libusb_context* context_ = nullptr;
  bool hotplug_registered_ = false;
  libusb_hotplug_callback_handle hotplug_ = 0;
  libusb_device_handle* handle_ = nullptr;
  bool claimed_ = false;
  bool detached_ = false;  // the kernel driver we detached, to reattach on close
  Endpoint endpoint_;
  std::vector<std::vector<unsigned char>> buffers_;
  std::vector<TransferPtr> transfers_;
  int in_flight_ = 0;
  bool lost_ = false;  // the device went away or broke: close once in_flight_ is 0
  int consecutive_errors_ = 0;
  Clock::time_point retry_at_ = Clock::now();
  Clock::duration backoff_;
};

UsbSession::UsbSession(const Skeleton& skeleton, const UsbSourceOptions& options,
                 UsbFrameSource::Shared& shared, const FrameSource::Callback& callback)
    : skeleton_(skeleton),
      options_(options),
      shared_(shared),
      callback_(callback),
      name_(id_text(options)),
      decoder_(skeleton.channels),
      backoff_(options.reconnect_min) {
  if (const int error = libusb_init(&context_); error != 0)
    throw std::runtime_error("usb: libusb cannot start: " + libusb_text(error));
  {
    const std::lock_guard lock(shared_.mutex);
    shared_.context = context_;
  }
  if (options_.hotplug && libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG) != 0) {
    const auto events = static_cast<libusb_hotplug_event>(LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED);
    hotplug_registered_ =
        libusb_hotplug_register_callback(context_, events, LIBUSB_HOTPLUG_NO_FLAGS,
                                         options_.id.vendor, options_.id.product,
                                         LIBUSB_HOTPLUG_MATCH_ANY, on_hotplug, this,
                                         &hotplug_) == LIBUSB_SUCCESS;
  }
}

UsbSession::~UsbSession() {
  cancel_all();
  // Transfers may be freed only after their callbacks ran; libusb runs those in event handling.
  while (in_flight_ > 0) wait_events(kEventWait);
  close_device();
  if (hotplug_registered_) libusb_hotplug_deregister_callback(context_, hotplug_);
  {
    const std::lock_guard lock(shared_.mutex);
    shared_.context = nullptr;
  }
  libusb_exit(context_);
}

void UsbSession::run() {
  while (!shared_.stop_requested.load(std::memory_order_acquire)) {
    if (handle_ == nullptr && Clock::now() >= retry_at_) connect();
    const Clock::duration until_retry =
        handle_ != nullptr ? Clock::duration(kEventWait) : retry_at_ - Clock::now();
    wait_events(std::clamp<Clock::duration>(until_retry, Clock::duration::zero(), kEventWait));
    if (lost_ && in_flight_ == 0) {
      close_device();
      schedule_retry();
    }
  }
}

void UsbSession::wait_events(Clock::duration longest) {
  const auto micros = std::chrono::duration_cast<std::chrono::microseconds>(longest).count();
  timeval timeout{static_cast<time_t>(micros / 1000000),
                  static_cast<suseconds_t>(micros % 1000000)};
  if (const int error = libusb_handle_events_timeout_completed(context_, &timeout, nullptr);
      error != 0 && error != LIBUSB_ERROR_INTERRUPTED)
    report("usb: event handling failed: " + libusb_text(error));
}

int LIBUSB_CALL UsbSession::on_hotplug(libusb_context*, libusb_device*, libusb_hotplug_event,
                                    void* self) {
  static_cast<UsbSession*>(self)->retry_at_ = Clock::now();  // registered for arrivals only
  return 0;                                                // stay registered
}

void UsbSession::connect() {
  try {
    open_matching();
    submit_all();
  } catch (const std::exception& error) {
    report(error.what());
    if (in_flight_ > 0) {  // a submit failed after others went out: close once they are back
      lost_ = true;
      cancel_all();
    } else {
      close_device();
      schedule_retry();
    }
    return;
  }
  decoder_.reset();
  backoff_ = options_.reconnect_min;
  consecutive_errors_ = 0;
  {
    const std::lock_guard lock(shared_.mutex);
    ++shared_.counters.connections;
    shared_.last_error.clear();
  }
  shared_.connected.store(true, std::memory_order_release);
}

void UsbSession::open_matching() {
  libusb_device** raw = nullptr;
  const ssize_t count = libusb_get_device_list(context_, &raw);
  if (count < 0)
    throw std::runtime_error("no device " + name_ + "; cannot list USB devices: " +
                             libusb_text(static_cast<int>(count)));
  const std::unique_ptr<libusb_device*, DeviceListDeleter> list(raw);
  for (ssize_t i = 0; i < count && handle_ == nullptr; ++i) {
    libusb_device* device = list.get()[i];
    libusb_device_descriptor descriptor{};
    if (libusb_get_device_descriptor(device, &descriptor) != 0 ||
        descriptor.idVendor != options_.id.vendor || descriptor.idProduct != options_.id.product)
      continue;
    if (const int error = libusb_open(device, &handle_); error != 0)
      throw std::runtime_error("cannot open " + name_ + " on bus " +
                               std::to_string(libusb_get_bus_number(device)) + " address " +
                               std::to_string(libusb_get_device_address(device)) + ": " +
                               libusb_text(error) +
                               (error == LIBUSB_ERROR_ACCESS ? " (udev rule for the device?)" : ""));
    if (!serial_matches(handle_, descriptor.iSerialNumber)) {
      libusb_close(handle_);
      handle_ = nullptr;
      continue;
    }
    claim(device);
  }
  if (handle_ == nullptr) throw std::runtime_error("no device " + name_ + "; waiting for it");
}

bool UsbSession::serial_matches(libusb_device_handle* handle, std::uint8_t index) const {
  if (options_.serial.empty()) return true;
  unsigned char serial[256] = {};
  const int length = index == 0 ? 0
                                : libusb_get_string_descriptor_ascii(handle, index, serial,
                                                                     sizeof serial);
  return length > 0 &&
         options_.serial == std::string(reinterpret_cast<const char*>(serial),
                                        static_cast<std::size_t>(length));
}

void UsbSession::claim(libusb_device* device) {
  endpoint_ = find_endpoint(device, options_, name_);
  // Detached by hand rather than with libusb's auto-detach, which fails the claim wherever the
  // kernel-driver query is unsupported (umockdev's emulated usbfs, some platforms); here "cannot
  // tell" just means there is no driver to detach.
  if (libusb_kernel_driver_active(handle_, options_.interface_number) == 1) {
    if (const int error = libusb_detach_kernel_driver(handle_, options_.interface_number);
        error != 0)
      throw std::runtime_error(name_ + ": cannot detach the kernel driver of interface " +
                               std::to_string(options_.interface_number) + ": " +
                               libusb_text(error));
    detached_ = true;
  }
  if (const int error = libusb_claim_interface(handle_, options_.interface_number); error != 0)
    throw std::runtime_error(name_ + ": cannot claim interface " +
                             std::to_string(options_.interface_number) + ": " +
                             libusb_text(error) +
                             (error == LIBUSB_ERROR_BUSY ? " (another program has it)" : ""));
  claimed_ = true;
}

void UsbSession::submit_all() {
  int bytes = options_.transfer_bytes;
  if (bytes == 0) {
    const int packet = static_cast<int>(usb_frame_bytes(skeleton_.channels));
    const int unit = std::max(endpoint_.max_packet, 1);
    bytes = (packet + unit - 1) / unit * unit;
  }
  buffers_.assign(static_cast<std::size_t>(options_.transfers),
                  std::vector<unsigned char>(static_cast<std::size_t>(bytes)));
  transfers_.clear();
  for (std::vector<unsigned char>& buffer : buffers_) {
    TransferPtr transfer(libusb_alloc_transfer(0));
    if (!transfer) throw std::bad_alloc();
    if (endpoint_.type == LIBUSB_TRANSFER_TYPE_BULK)
      libusb_fill_bulk_transfer(transfer.get(), handle_, endpoint_.address, buffer.data(), bytes,
                                on_transfer, this, 0);
    else
      libusb_fill_interrupt_transfer(transfer.get(), handle_, endpoint_.address, buffer.data(),
                                     bytes, on_transfer, this, 0);
    if (const int error = libusb_submit_transfer(transfer.get()); error != 0)
      throw std::runtime_error(name_ + ": cannot submit a transfer: " + libusb_text(error));
    ++in_flight_;
    transfers_.push_back(std::move(transfer));
  }
}

void LIBUSB_CALL UsbSession::on_transfer(libusb_transfer* transfer) {
  static_cast<UsbSession*>(transfer->user_data)->completed(transfer);
}

void UsbSession::completed(libusb_transfer* transfer) noexcept {
  --in_flight_;
  switch (transfer->status) {
    case LIBUSB_TRANSFER_COMPLETED:
      consecutive_errors_ = 0;
      try {
        deliver(*transfer);
      } catch (const std::exception& error) {
        // Not past libusb's C frames: the callback's exception ends the source.
        report(std::string("usb: the frame callback failed: ") + error.what());
        shared_.stop_requested.store(true, std::memory_order_release);
      } catch (...) {
        report("usb: the frame callback failed: unknown exception");
        shared_.stop_requested.store(true, std::memory_order_release);
      }
      resubmit(transfer);
      return;
    case LIBUSB_TRANSFER_NO_DEVICE:
      lose("device " + name_ + " disconnected; waiting for it to come back");
      return;
    case LIBUSB_TRANSFER_CANCELLED:
      return;  // stop() or lose() asked for it
    case LIBUSB_TRANSFER_TIMED_OUT:  // no timeout is set; a platform may still report one
      resubmit(transfer);
      return;
    default: {  // stall, overflow, error
      {
        const std::lock_guard lock(shared_.mutex);
        ++shared_.counters.transfer_errors;
      }
      if (++consecutive_errors_ >= kMaxConsecutiveErrors)
        lose("device " + name_ + ": " + std::to_string(consecutive_errors_) +
             " transfers failed in a row (" + libusb_error_name(transfer->status) +
             "); reopening it");
      else
        resubmit(transfer);
    }
  }
}

void UsbSession::deliver(const libusb_transfer& transfer) {
  const int before_bad = decoder_.counters().last_bad_channels;
  const std::int64_t before_bad_values = decoder_.counters().bad_values;
  // Stamped on the host's clock when the transfer completed: the runtime measures latency
  // against that clock, and a device's clock is neither synchronised with it nor trusted.
  const double received = steady_seconds();
  decoder_.feed({transfer.buffer, static_cast<std::size_t>(transfer.actual_length)},
                [this, received](const UsbFrame& frame) {
                  callback_(Frame{frame.channels.data(), static_cast<int>(frame.sequence),
                                  received});
                  shared_.frames.fetch_add(1, std::memory_order_relaxed);
                });
  if (decoder_.counters().bad_values != before_bad_values)
    report("device " + name_ + " sends non-finite channel values; " +
           std::to_string(decoder_.counters().bad_values) + " packets dropped for them");
  if (decoder_.counters().last_bad_channels != before_bad)
    report("device " + name_ + " sends frames of " +
           std::to_string(decoder_.counters().last_bad_channels) + " channels; skeleton '" +
           skeleton_.name + "' has " + std::to_string(skeleton_.channels));
  publish_counters();
}

void UsbSession::resubmit(libusb_transfer* transfer) noexcept {
  if (lost_ || shared_.stop_requested.load(std::memory_order_acquire)) return;
  const int error = libusb_submit_transfer(transfer);
  if (error == 0) {
    ++in_flight_;
    return;
  }
  lose(error == LIBUSB_ERROR_NO_DEVICE
           ? "device " + name_ + " disconnected; waiting for it to come back"
           : "device " + name_ + ": cannot resubmit a transfer: " + libusb_text(error));
}

void UsbSession::lose(const std::string& why) noexcept {
  if (!lost_) report(why);
  lost_ = true;
  shared_.connected.store(false, std::memory_order_release);
  cancel_all();
}

void UsbSession::cancel_all() noexcept {
  if (in_flight_ == 0) return;
  // Cancelling a transfer that already completed fails harmlessly (LIBUSB_ERROR_NOT_FOUND).
  for (const TransferPtr& transfer : transfers_) (void)libusb_cancel_transfer(transfer.get());
}

void UsbSession::close_device() noexcept {
  if (handle_ == nullptr) return;
  transfers_.clear();  // every callback has run: in_flight_ is 0
  if (claimed_) (void)libusb_release_interface(handle_, options_.interface_number);
  if (detached_) (void)libusb_attach_kernel_driver(handle_, options_.interface_number);
  libusb_close(handle_);
  handle_ = nullptr;
  claimed_ = detached_ = lost_ = false;
  shared_.connected.store(false, std::memory_order_release);
}

void UsbSession::schedule_retry() noexcept {
  retry_at_ = Clock::now() + backoff_;
  backoff_ = std::min<Clock::duration>(2 * backoff_, options_.reconnect_max);
}

void UsbSession::report(const std::string& error) noexcept {
  try {
    const std::lock_guard lock(shared_.mutex);
    shared_.last_error = error;
  } catch (...) {
    // Out of memory for the message: the counters still tell.
  }
}

void UsbSession::publish_counters() noexcept {
  const std::lock_guard lock(shared_.mutex);
  shared_.counters.decoder = decoder_.counters();
}

UsbFrameSource::UsbFrameSource(Skeleton skeleton, UsbSourceOptions options)
    : skeleton_(std::move(skeleton)), options_(std::move(options)) {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("usb source: " + what);
  };
  if (skeleton_.channels <= 0 || skeleton_.channels > kUsbFrameMaxChannels)
    fail("the skeleton has " + std::to_string(skeleton_.channels) + " channels, expected 1.." +
         std::to_string(kUsbFrameMaxChannels));
  if (options_.transfers < 1 || options_.transfers > 64)
    fail("transfers must be 1..64, got " + std::to_string(options_.transfers));
  if (options_.transfer_bytes < 0)
    fail("transfer_bytes must be 0 (automatic) or positive, got " +
         std::to_string(options_.transfer_bytes));
  if (options_.interface_number < 0 || options_.interface_number > 255)
    fail("interface must be 0..255, got " + std::to_string(options_.interface_number));
  if (options_.endpoint != 0 && (options_.endpoint < 0x81 || options_.endpoint > 0x8F))
    fail("endpoint must be an IN address 0x81..0x8f or 0, got " +
         std::to_string(options_.endpoint));
  if (options_.reconnect_min.count() <= 0 || options_.reconnect_max < options_.reconnect_min)
    fail("reconnect backoff needs 0 < min <= max");
}

UsbFrameSource::~UsbFrameSource() { stop(); }

void UsbFrameSource::start(Callback callback) {
  const auto reset = [this] {
    shared_.stop_requested.store(false, std::memory_order_relaxed);
    shared_.frames.store(0, std::memory_order_relaxed);
    const std::lock_guard lock(shared_.mutex);
    shared_.counters = {};
    shared_.last_error.clear();
  };
  thread_.start("mocapseg-usb", "usb source: start() while running", reset,
                [this, callback = std::move(callback)] { run(callback); });
}

void UsbFrameSource::run(const Callback& callback) noexcept {
  try {
    UsbSession session(skeleton_, options_, shared_, callback);
    session.run();
  } catch (const std::exception& error) {
    const std::lock_guard lock(shared_.mutex);
    shared_.last_error = error.what();
  } catch (...) {
    const std::lock_guard lock(shared_.mutex);
    shared_.last_error = "usb: unknown exception";
  }
  shared_.connected.store(false, std::memory_order_release);
}

void UsbFrameSource::stop() {
  shared_.stop_requested.store(true, std::memory_order_release);
  {
    const std::lock_guard lock(shared_.mutex);
    if (shared_.context != nullptr) libusb_interrupt_event_handler(shared_.context);
  }
  thread_.join();
}

void UsbFrameSource::wait() { thread_.join(); }

SourceStatus UsbFrameSource::status() const {
  SourceStatus status;
  status.running = thread_.running();
  status.connected = shared_.connected.load(std::memory_order_acquire);
  status.frames = shared_.frames.load(std::memory_order_relaxed);
  const std::lock_guard lock(shared_.mutex);
  status.dropped = shared_.counters.decoder.dropped;
  status.last_error = shared_.last_error;
  return status;
}

UsbSourceCounters UsbFrameSource::counters() const {
  const std::lock_guard lock(shared_.mutex);
  return shared_.counters;
}

std::string UsbFrameSource::diagnostics() const {
  const UsbSourceCounters c = counters();
  return std::to_string(c.connections) + " connections; " + std::to_string(c.decoder.bad_crc) +
         " bad CRC, " + std::to_string(c.decoder.bad_header) + " bad header, " +
         std::to_string(c.decoder.bad_values) + " bad values, " +
         std::to_string(c.decoder.duplicates) + " duplicate, " + std::to_string(c.decoder.late) +
         " late, " + std::to_string(c.decoder.garbage_bytes) + " garbage bytes, " +
         std::to_string(c.transfer_errors) + " transfer errors";
}

}  // namespace mocapseg::drivers
