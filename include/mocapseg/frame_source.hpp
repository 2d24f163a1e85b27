// What every frame producer offers the runtime: the replay driver, the USB driver and the network
// receivers (MVN, NatNet) all hand timestamped Frames of one Skeleton to a callback on a thread of
// their own, so the runtime and the core never know where frames come from.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include "mocapseg/acclaim.hpp"
#include "mocapseg/streaming.hpp"

namespace mocapseg {

/// Seconds on the steady clock: the timebase of Frame::timestamp from every live source (replay,
/// USB, network), which the runtime measures latency against. A device's own clock is not it.
[[nodiscard]] inline double steady_seconds(
    std::chrono::steady_clock::time_point at = std::chrono::steady_clock::now()) noexcept {
  return std::chrono::duration<double>(at.time_since_epoch()).count();
}

struct SourceStatus {
  bool running = false;      ///< the source's thread is producing (or waiting for) frames
  bool connected = false;    ///< a device or sender is there now (a file always is while running)
  std::int64_t frames = 0;   ///< frames whose callback has returned, since start()
  std::int64_t dropped = 0;  ///< frames the source knows it lost (sequence gaps, bad packets)
  std::string last_error;    ///< the latest problem (fatal or not), naming file, device or peer
};

class FrameSource {
 public:
  using Callback = std::function<void(const Frame&)>;

  virtual ~FrameSource() = default;

  /// Starts the source's thread, which calls `callback` once per frame. A Frame's channels are
  /// valid only during the call. Throws std::logic_error when already running.
  virtual void start(Callback callback) = 0;
  /// Asks the thread to stop and joins it. Safe to call twice; from the callback it only asks.
  virtual void stop() = 0;
  /// Joins the thread once the source has ended by itself (a file played out, a fatal error).
  virtual void wait() = 0;
  [[nodiscard]] virtual SourceStatus status() const = 0;
  /// The skeleton whose channels every Frame carries.
  [[nodiscard]] virtual const Skeleton& skeleton() const = 0;
  /// What the source counted beyond status(), as one line for a log ("1200 packets; 0 lost,
  /// ..."); empty when it has nothing to add.
  [[nodiscard]] virtual std::string diagnostics() const { return {}; }
};

}  // namespace mocapseg
