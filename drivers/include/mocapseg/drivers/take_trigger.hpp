// Take triggers: the XML packets Vicon (Nexus, Shogun), OptiTrack Motive and Qualisys QTM send
// over UDP when a capture starts and stops, e.g. (Vicon's "remote control" format)
//   <?xml version="1.0" encoding="UTF-8" standalone="no" ?>
//   <CaptureStart><Name VALUE="walk_01"/><DatabasePath VALUE="D:/db"/><Delay VALUE="0"/>
//   <PacketID VALUE="7"/></CaptureStart>
// and <CaptureStop RESULT="SUCCESS"> with the same children. Senders repeat a packet to survive
// loss; a repeat has the same PacketID and is ignored.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

namespace mocapseg::drivers {

struct TakeTrigger {
  enum class Kind { start, stop };
  Kind kind = Kind::start;
  std::string name;                    ///< the take's name (Name VALUE); may be empty
  std::optional<std::int64_t> packet;  ///< PacketID VALUE, when present
  /// "address:port" the packet came from: set by TriggerListener (parse_take_trigger: empty).
  std::string sender;
};

/// The trigger in one packet, or nothing when it is not a CaptureStart/CaptureStop document.
[[nodiscard]] std::optional<TakeTrigger> parse_take_trigger(std::string_view packet);

namespace detail {
struct TriggerListenerImpl;
}

/// Listens for trigger packets on a UDP port (its own io_context and thread "mocapseg-trigger")
/// and calls `on_trigger` on that thread for each new one. Bad packets are counted and ignored;
/// an exception from the callback is kept in last_error(), naming the listener and the sender,
/// and the listener goes on.
class TriggerListener {
 public:
  using Callback = std::function<void(const TakeTrigger&)>;

  /// Binds host:port (port 0: ephemeral, see port()); throws std::runtime_error naming the
  /// address when it cannot. Broadcasts are received when host is 0.0.0.0.
  TriggerListener(const std::string& host, std::uint16_t port, Callback on_trigger);
  ~TriggerListener();  ///< stop()
  TriggerListener(const TriggerListener&) = delete;
  TriggerListener& operator=(const TriggerListener&) = delete;

  void stop() noexcept;  ///< joins the thread; idempotent; not from the callback
  [[nodiscard]] std::uint16_t port() const;
  [[nodiscard]] std::int64_t ignored() const;  ///< packets that were not triggers, and repeats
  [[nodiscard]] std::string last_error() const;

 private:
  std::unique_ptr<detail::TriggerListenerImpl> impl_;
};

}  // namespace mocapseg::drivers
