// OSC 1.0 over UDP, for live-performance tools (Max/MSP, TouchDesigner, SuperCollider) that speak
// OSC rather than JSON:
//   /mocapseg/boundary ,siii  type ("provisional" | "refined" | "retracted"), id, frame, emitted_at
//   /mocapseg/end      ,i     frames
// One message per datagram (no bundles): a lost datagram loses one event, never a batch.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "mocapseg/sinks/fanout.hpp"

namespace mocapseg::sinks {

/// The OSC 1.0 argument types mocapseg sends: int32 'i', float32 'f', string 's'.
using OscArgument = std::variant<std::int32_t, float, std::string>;

/// One OSC message: address and type tag string, then the arguments; strings NUL-terminated and
/// padded with NULs to a multiple of 4 bytes, numbers big-endian. Pure, so tests check the bytes.
[[nodiscard]] std::vector<std::uint8_t> osc_message(std::string_view address,
                                                    std::span<const OscArgument> arguments);

template <class... Args>
[[nodiscard]] std::vector<std::uint8_t> osc_message(std::string_view address,
                                                    const Args&... arguments) {
  const OscArgument list[] = {OscArgument(arguments)..., OscArgument(0)};  // never zero-length
  return osc_message(address, std::span<const OscArgument>(list, sizeof...(Args)));
}

/// The OSC message for one event line (the wire format); empty if the line is not an event.
[[nodiscard]] std::vector<std::uint8_t> osc_message_for_line(const std::string& line);

/// Sends each event as one OSC datagram to host:port. The socket is non-blocking: a full send
/// buffer drops the datagram rather than stall the sink's thread.
class OscSink : public EventSink {
 public:
  /// Resolves host (a name or address) now; throws boost::system::system_error naming
  /// host:port if it cannot.
  OscSink(const std::string& host, std::uint16_t port);
  ~OscSink() override;
  void deliver(const EventPtr& event) noexcept override;
  [[nodiscard]] std::uint64_t sent() const;  ///< datagrams the socket took

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;  // keeps Boost.Asio out of this header
};

}  // namespace mocapseg::sinks
