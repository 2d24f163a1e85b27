// ViewServer: the live view in a browser (default bind 127.0.0.1, as TcpEventServer). Plain HTTP
// serves one self-contained page (sinks/web/, compiled into the binary: nothing from the
// internet); the page opens a WebSocket on /ws and receives JSON text messages:
//   {"type":"take", "take", "fps", "parents": [...], "curves": {"names", "max", "threshold"}}
//                      a take starts (the stick figure; what the curves are, TakeStart::curves)
//   {"type":"frames", "take", "frame", "latency_us", "latency_max_us", "dropped", "view_dropped",
//    "curves": [[frame, first, second], ...], "pose": [x, y, z, ...]}
//                      at most every Options::update_interval: the curve samples since the last
//                      message (the paper's angle and distance CCFs on [0, 180], or a scale-free
//                      detector's score, `second` unused) and the newest pose
//   every event line as it is (event_line.hpp; "end" carries the take's segments)
//   {"type":"events", "events": [line, ...]}                     on connect: the take's events
//   {"type":"sidecars", "take", "json", "csv"}                  after "end": download paths
// A page that connects late gets the take, its curves so far (one "frames" message), its events and
// its sidecars first. GET /sidecar/<n>.json (.csv), the paths the "sidecars" message gives (n
// counts the ended takes: a take's name may need URL escaping, a number not), returns the bytes
// --out writes for that take, as an attachment named <take>.segments.json (.csv).
//
// Never waits for a browser: per-frame data crosses from the segmenter thread through a bounded
// lock-free ring (drop-oldest, counted in "view_dropped"); a page whose queue exceeds
// max_queue_messages ("queue full") or whose write does not complete within write_timeout
// ("write timeout") is disconnected and listed in disconnects(), as a slow TCP client is.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mocapseg/sinks/fanout.hpp"
#include "mocapseg/sinks/frame_observer.hpp"
#include "mocapseg/sinks/tcp_server.hpp"

namespace mocapseg::sinks {

namespace detail {
struct ViewServerImpl;  // the io thread's state, in view_server.cpp
}

struct ViewServerOptions {
  double fps = 120;  ///< capture rate: the page's timecode and the sidecars
  std::chrono::milliseconds update_interval{33};  ///< browser updates: 30 Hz
  std::size_t max_queue_messages = 64;            ///< per page (2 s at 30 Hz) before dropping it
  std::chrono::milliseconds write_timeout{2000};
  /// SO_SNDBUF of each page's socket, bytes (0: the system's, which grows to megabytes): what a
  /// stalled page can hold in the kernel before its queue starts to fill.
  int send_buffer = 0;
  std::size_t telemetry_slots = 1024;  ///< segmenter -> io ring; a power of two
  /// Curve samples kept for pages that connect late (40 min at 60 samples a second).
  std::size_t history_samples = 1 << 17;
};

/// A page dropped for being slow: the same report as a TCP client's.
using ViewDisconnect = TcpDisconnect;

class ViewServer : public EventSink, public FrameObserver {
 public:
  using Options = ViewServerOptions;

  /// Binds host:port (port 0: an ephemeral one, see port()) and starts the "mocapseg-view"
  /// thread that owns every socket. Throws boost::system::system_error naming host:port if it
  /// cannot resolve or bind it.
  explicit ViewServer(const std::string& host = "127.0.0.1", std::uint16_t port = 0,
                      Options options = {});
  ~ViewServer() override;  ///< stop()
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  /// The fan-out's thread: hands the event line to the server's thread (one post).
  void deliver(const EventPtr& event) noexcept override;
  int begin_take(const TakeStart& start) override;
  /// The segmenter's thread: one push into the ring, dropping the oldest sample when full. The
  /// ring has one producer: one take at a time feeds a server (takes follow one another).
  void observe(const FrameTelemetry& telemetry) noexcept override;

  /// Closes the acceptor and every connection, joins the thread. Idempotent; not from a handler.
  void stop() noexcept;

  [[nodiscard]] std::uint16_t port() const;
  [[nodiscard]] std::size_t pages() const;  ///< connected WebSocket clients
  [[nodiscard]] std::vector<ViewDisconnect> disconnects() const;

 private:
  std::unique_ptr<detail::ViewServerImpl> impl_;  // keeps Boost out of this header
};

}  // namespace mocapseg::sinks
