// TcpEventServer: serves event lines to any number of TCP clients (default bind 127.0.0.1: events
// describe a person, so the network sees them only if asked to).
//
// Protocol. A client connects and may send one first line within Options::first_line_grace:
//   since <seq>\n   every event with seq > <seq> (from the event log, then the server's recent
//                   history), followed by live events, without gap or duplicate (deduped by seq)
//   anything else   (an empty line, say) starts the live stream at once
// Without a first line the live stream starts when the grace period ends; events published in the
// meantime are buffered, not lost. After that, input is read and ignored. The server writes one
// JSON line per event (event_line.hpp) and never waits for a client: a client whose queue exceeds
// max_queue_lines ("queue full") or whose write does not complete within write_timeout ("write
// timeout") is disconnected, logged to stderr and listed in disconnects().
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mocapseg/sinks/event_log.hpp"
#include "mocapseg/sinks/fanout.hpp"

namespace mocapseg::sinks {

namespace detail {
struct TcpServerImpl;  // the io thread's state, in tcp_server.cpp
}

struct TcpServerOptions {
  std::size_t max_queue_lines = 1024;  ///< live lines queued per client before disconnecting
  std::chrono::milliseconds write_timeout{2000};
  std::chrono::milliseconds first_line_grace{200};  ///< wait for `since` before streaming live
  /// Recent events kept in memory: they fill the gap when the log's thread lags the server's, and
  /// serve `since` without a log.
  std::size_t history_lines = 1024;
};

struct TcpDisconnect {
  std::string peer;    ///< "address:port"
  std::string reason;  ///< "queue full" or "write timeout"
};

class TcpEventServer : public EventSink {
 public:
  using Options = TcpServerOptions;

  /// Binds host:port (port 0: an ephemeral one, see port()) and starts the "mocapseg-tcp" thread
  /// that owns every socket. log_for_replay may be null (then `since` has only the history).
  /// Throws boost::system::system_error naming host:port if it cannot resolve or bind it.
  explicit TcpEventServer(const std::string& host = "127.0.0.1", std::uint16_t port = 0,
                          std::shared_ptr<EventLogSink> log_for_replay = nullptr,
                          Options options = {});
  ~TcpEventServer() override;  ///< stop()
  TcpEventServer(const TcpEventServer&) = delete;
  TcpEventServer& operator=(const TcpEventServer&) = delete;

  /// Hands the event to the server's thread (one post; no socket I/O here).
  void deliver(const EventPtr& event) noexcept override;

  /// Closes the acceptor and every client, joins the thread. Idempotent; not from a handler.
  void stop() noexcept;

  [[nodiscard]] std::uint16_t port() const;
  [[nodiscard]] std::size_t clients() const;  ///< connected clients
  [[nodiscard]] std::vector<TcpDisconnect> disconnects() const;

 private:
  std::unique_ptr<detail::TcpServerImpl> impl_;  // keeps Boost.Asio out of this header
};

}  // namespace mocapseg::sinks
