// What the sinks' Asio servers (TCP events, live view) share: binding a listener, naming a peer,
// the one named thread that runs their io_context, and its shutdown.
#pragma once

#include <pthread.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>
#include <thread>
#include <utility>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>

namespace mocapseg::sinks::detail {

/// Binds and listens on host:port (port 0: an ephemeral one); returns the port bound.
/// Throws boost::system::system_error naming host:port if it cannot.
inline std::uint16_t listen_on(boost::asio::ip::tcp::acceptor& acceptor, const std::string& host,
                               std::uint16_t port) {
  using tcp = boost::asio::ip::tcp;
  try {
    tcp::resolver resolver(acceptor.get_executor());
    const tcp::endpoint endpoint =
        resolver.resolve(host, std::to_string(port)).begin()->endpoint();
    acceptor.open(endpoint.protocol());
    acceptor.set_option(tcp::acceptor::reuse_address(true));  // restart without TIME_WAIT
    acceptor.bind(endpoint);
    acceptor.listen();
    return acceptor.local_endpoint().port();
  } catch (const boost::system::system_error& e) {
    throw boost::system::system_error(e.code(),
                                      "cannot listen on " + host + ":" + std::to_string(port));
  }
}

/// The start of a server's accept handler: whether to take `socket`. Not while stopping; not when
/// the accept failed (out of file descriptors, say): that is reported on stderr as `name`, and
/// `accept_again` runs after 100 ms on `retry` instead of spinning on the error. A socket taken
/// gets TCP_NODELAY: what the servers send is small and wanted now.
template <class AcceptAgain>
bool take_accepted(const boost::system::error_code& ec, boost::asio::ip::tcp::socket& socket,
                   const std::atomic<bool>& stopped, boost::asio::steady_timer& retry,
                   const char* name, AcceptAgain accept_again) {
  if (stopped.load() || ec == boost::asio::error::operation_aborted) return false;
  if (ec) {
    std::fprintf(stderr, "%s: accept failed: %s\n", name, ec.message().c_str());
    retry.expires_after(std::chrono::milliseconds(100));
    retry.async_wait([&stopped, accept_again](const boost::system::error_code& wait_ec) {
      if (!wait_ec && !stopped.load()) accept_again();
    });
    return false;
  }
  boost::system::error_code ignored;
  socket.set_option(boost::asio::ip::tcp::no_delay(true), ignored);
  return true;
}

/// "address:port" of a connected socket, "?" once it is gone.
inline std::string peer_name(const boost::asio::ip::tcp::socket& socket) {
  boost::system::error_code ec;
  const boost::asio::ip::tcp::endpoint peer = socket.remote_endpoint(ec);
  if (ec) return "?";
  return peer.address().to_string() + ":" + std::to_string(peer.port());
}

/// The server's own thread, `name` (at most 15 characters), running `io` until it stops. A
/// handler's exception (bad_alloc) is reported on stderr and the loop goes on serving the others.
inline std::thread run_io_thread(boost::asio::io_context& io, const char* name) {
  return std::thread([&io, name] {
    pthread_setname_np(pthread_self(), name);
    for (;;) {
      try {
        io.run();
        return;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", name, e.what());
      }
    }
  });
}

/// Hands `handler` to the io thread from any thread. A bad_alloc loses this one handler (a
/// server misses one event) rather than the process.
template <class Handler>
void post_or_drop(boost::asio::io_context& io, Handler handler) noexcept {
  try {
    boost::asio::post(io, std::move(handler));
  } catch (...) {
  }
}

using WorkGuard = boost::asio::executor_work_guard<boost::asio::io_context::executor_type>;

/// Asks the io thread to end: `close_all` (closing the acceptor, timers and connections) runs on
/// it, then the work guard goes, so run() returns once the cancelled handlers have run. If even
/// posting fails (bad_alloc), the loop is stopped outright.
template <class CloseAll>
void post_shutdown(boost::asio::io_context& io, WorkGuard& guard, CloseAll close_all) noexcept {
  try {
    boost::asio::post(io, [&guard, close_all] {
      close_all();
      guard.reset();
    });
  } catch (...) {
    io.stop();
  }
}

/// Joins the io thread, unless called from it (a handler that stops its own server).
inline void join_io_thread(std::thread& thread) noexcept {
  if (thread.joinable() && thread.get_id() != std::this_thread::get_id()) thread.join();
}

}  // namespace mocapseg::sinks::detail
