#include "mocapseg/sinks/tcp_server.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <charconv>
#include <cstdio>
#include <deque>
#include <istream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/read_until.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/streambuf.hpp>
#include <boost/asio/write.hpp>

#include "asio_server.hpp"

namespace mocapseg::sinks {
namespace {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using error_code = boost::system::error_code;
using detail::peer_name;

// One write carries at most this much, so write_timeout measures a bounded amount of data.
constexpr std::size_t kBatchLines = 256;
constexpr std::size_t kBatchBytes = 64 * 1024;
constexpr char kNewline = '\n';

/// "since <seq>" -> seq; anything else -> nothing.
std::optional<std::uint64_t> parse_since(std::string line) {
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
  constexpr std::string_view prefix = "since ";
  if (!line.starts_with(prefix)) return std::nullopt;
  std::uint64_t seq = 0;
  const char* first = line.data() + prefix.size();
  const char* last = line.data() + line.size();
  while (first < last && *first == ' ') ++first;
  const auto [end, ec] = std::from_chars(first, last, seq);
  if (ec != std::errc() || end != last || first == last) return std::nullopt;
  return seq;
}

}  // namespace

class TcpSession;

namespace detail {
struct TcpServerImpl {
  using Options = TcpServerOptions;
  TcpServerImpl(std::shared_ptr<EventLogSink> log_sink, Options opts)
      : options(opts),
        log(std::move(log_sink)),
        guard(asio::make_work_guard(io)),
        acceptor(io),
        accept_retry(io) {}

  void accept();
  void on_event(const EventPtr& event);
  void session_closed(const std::shared_ptr<TcpSession>& session, const std::string& peer,
                      const char* reason, std::size_t queued);

  const Options options;
  const std::shared_ptr<EventLogSink> log;
  asio::io_context io;
  WorkGuard guard;
  tcp::acceptor acceptor;
  asio::steady_timer accept_retry;
  std::thread thread;
  std::uint16_t port = 0;
  std::atomic<bool> stopped{false};
  std::atomic<std::size_t> client_count{0};

  // io thread only
  std::set<std::shared_ptr<TcpSession>> sessions;
  std::deque<EventPtr> history;

  mutable std::mutex disconnects_mutex;
  std::vector<TcpDisconnect> disconnects;
};
}  // namespace detail

/// One client. Lives on the io thread only; handlers keep it alive through shared_from_this.
class TcpSession : public std::enable_shared_from_this<TcpSession> {
 public:
  TcpSession(detail::TcpServerImpl& server, tcp::socket socket)
      : server_(server),
        socket_(std::move(socket)),
        peer_(peer_name(socket_)),
        grace_timer_(server.io),
        write_timer_(server.io),
        first_line_(256) {}  // a longer first line is no `since`

  void start() {
    grace_timer_.expires_after(server_.options.first_line_grace);
    grace_timer_.async_wait([self = shared_from_this()](const error_code& ec) {
      if (!ec && self->mode_ == Mode::waiting) self->go_live();
    });
    asio::async_read_until(socket_, first_line_, kNewline,
                           [self = shared_from_this()](const error_code& ec, std::size_t) {
                             self->on_first_line(ec);
                           });
  }

  /// A live event, in seq order. O(1) unless it starts a write.
  void offer(const EventPtr& event) {
    if (mode_ == Mode::closed || event->seq <= last_seq_) return;  // already queued by a replay
    if (queue_.size() - replay_left_ >= server_.options.max_queue_lines) {
      close("queue full");
      return;
    }
    queue_.push_back(event);
    last_seq_ = event->seq;
    write_next();
  }

  /// reason null: the peer left or the server stops (not a disconnect worth reporting).
  void close(const char* reason) {
    if (mode_ == Mode::closed) return;
    mode_ = Mode::closed;
    error_code ignored;
    socket_.shutdown(tcp::socket::shutdown_both, ignored);
    socket_.close(ignored);
    grace_timer_.cancel();
    write_timer_.cancel();
    const std::size_t queued = queue_.size();
    queue_.clear();
    server_.session_closed(shared_from_this(), peer_, reason, queued);
  }

 private:
  enum class Mode { waiting, live, closed };

  void on_first_line(const error_code& ec) {
    if (mode_ == Mode::closed) return;
    if (ec == asio::error::eof) {  // nothing more will come; the client may still read
      if (mode_ == Mode::waiting) go_live();
      return;
    }
    if (ec && ec != asio::error::not_found) {
      close(nullptr);
      return;
    }
    if (mode_ == Mode::waiting) {
      if (!ec) {
        std::istream in(&first_line_);
        std::string line;
        std::getline(in, line);
        if (const auto seq = parse_since(line)) replay_since(*seq);
      }
      go_live();
    }  // else the grace period is over: a late `since` is ignored, the stream has started
    read_discard();
  }

  /// Queues every event with seq > `since` ahead of the live ones buffered so far. The log may lag
  /// the server (each sink has its own thread) and the history may not reach back far enough, so
  /// the union of log, history and buffered live events, keyed by seq, is what has no gap.
  void replay_since(std::uint64_t since) {
    std::map<std::uint64_t, EventPtr> merged;
    if (server_.log) {
      try {
        for (OutgoingEvent& e : server_.log->read_since(since))
          merged.emplace(e.seq, std::make_shared<const OutgoingEvent>(std::move(e)));
      } catch (const std::exception& e) {
        std::fprintf(stderr, "mocapseg-tcp: %s: replay from the log failed: %s\n", peer_.c_str(),
                     e.what());
      }
    }
    for (const EventPtr& e : server_.history)
      if (e->seq > since) merged.emplace(e->seq, e);
    for (const EventPtr& e : queue_)
      if (e->seq > since) merged.emplace(e->seq, e);
    queue_.clear();
    for (auto& [seq, e] : merged) queue_.push_back(std::move(e));
    // The replay itself does not count against max_queue_lines: the client asked for it.
    replay_left_ = queue_.size();
    last_seq_ = std::max({last_seq_, since, merged.empty() ? 0 : merged.rbegin()->first});
  }

  void go_live() {
    mode_ = Mode::live;
    grace_timer_.cancel();
    write_next();
  }

  void read_discard() {
    socket_.async_read_some(asio::buffer(discard_),
                            [self = shared_from_this()](const error_code& ec, std::size_t) {
                              if (self->mode_ == Mode::closed || ec == asio::error::eof) return;
                              if (ec) {
                                self->close(nullptr);
                                return;
                              }
                              self->read_discard();
                            });
  }

  void write_next() {
    if (mode_ != Mode::live || writing_ || queue_.empty()) return;
    batch_.clear();
    buffers_.clear();
    std::size_t bytes = 0;
    while (!queue_.empty() && batch_.size() < kBatchLines && bytes < kBatchBytes) {
      EventPtr e = std::move(queue_.front());
      queue_.pop_front();
      if (replay_left_ > 0) --replay_left_;
      bytes += e->line.size() + 1;
      buffers_.push_back(asio::buffer(e->line));
      buffers_.push_back(asio::buffer(&kNewline, 1));
      batch_.push_back(std::move(e));
    }
    writing_ = true;
    const std::uint64_t generation = ++write_generation_;
    write_timer_.expires_after(server_.options.write_timeout);
    write_timer_.async_wait([self = shared_from_this(), generation](const error_code& ec) {
      // A timer that fired as the write completed must not close the next write's session.
      if (ec || !self->writing_ || generation != self->write_generation_) return;
      self->close("write timeout");
    });
    asio::async_write(socket_, buffers_,
                      [self = shared_from_this()](const error_code& ec, std::size_t) {
                        self->writing_ = false;
                        if (self->mode_ == Mode::closed) return;
                        if (ec) {
                          self->close(nullptr);
                          return;
                        }
                        self->write_timer_.cancel();
                        self->write_next();
                      });
  }

  detail::TcpServerImpl& server_;
  tcp::socket socket_;
  const std::string peer_;
  asio::steady_timer grace_timer_, write_timer_;
  asio::streambuf first_line_;
  std::array<char, 512> discard_{};
  std::deque<EventPtr> queue_;
  std::size_t replay_left_ = 0;  // queue_'s front lines that came from a replay
  std::vector<EventPtr> batch_;  // the lines being written stay alive until the write ends
  std::vector<asio::const_buffer> buffers_;
  bool writing_ = false;
  std::uint64_t write_generation_ = 0;
  std::uint64_t last_seq_ = 0;  // highest seq queued: the dedupe between replay and live
  Mode mode_ = Mode::waiting;
};

void detail::TcpServerImpl::accept() {
  acceptor.async_accept([this](const error_code& ec, tcp::socket socket) {
    if (!take_accepted(ec, socket, stopped, accept_retry, "mocapseg-tcp", [this] { accept(); }))
      return;
    auto session = std::make_shared<TcpSession>(*this, std::move(socket));
    sessions.insert(session);
    client_count = sessions.size();
    session->start();
    accept();
  });
}

void detail::TcpServerImpl::on_event(const EventPtr& event) {
  if (stopped.load()) return;
  if (options.history_lines > 0) {
    history.push_back(event);
    if (history.size() > options.history_lines) history.pop_front();
  }
  // offer() may close (and erase) that session: advance before calling it.
  for (auto it = sessions.begin(); it != sessions.end();) {
    const std::shared_ptr<TcpSession> session = *it++;
    session->offer(event);
  }
}

void detail::TcpServerImpl::session_closed(const std::shared_ptr<TcpSession>& session,
                                           const std::string& peer, const char* reason,
                                           std::size_t queued) {
  sessions.erase(session);
  client_count = sessions.size();
  if (reason == nullptr) return;
  std::fprintf(stderr, "mocapseg-tcp: disconnected %s: %s (%zu lines queued)\n", peer.c_str(),
               reason, queued);
  std::lock_guard lock(disconnects_mutex);
  disconnects.push_back({peer, reason});
}

TcpEventServer::TcpEventServer(const std::string& host, std::uint16_t port,
                               std::shared_ptr<EventLogSink> log_for_replay, Options options)
    : impl_(std::make_unique<detail::TcpServerImpl>(std::move(log_for_replay), options)) {
  impl_->port = detail::listen_on(impl_->acceptor, host, port);
  impl_->accept();
  impl_->thread = detail::run_io_thread(impl_->io, "mocapseg-tcp");
}

TcpEventServer::~TcpEventServer() { stop(); }

void TcpEventServer::deliver(const EventPtr& event) noexcept {
  if (impl_->stopped.load()) return;
  detail::TcpServerImpl* impl = impl_.get();
  detail::post_or_drop(impl->io, [impl, event] { impl->on_event(event); });
}

void TcpEventServer::stop() noexcept {
  detail::TcpServerImpl* impl = impl_.get();
  if (!impl->stopped.exchange(true)) {
    detail::post_shutdown(impl->io, impl->guard, [impl] {
      error_code ignored;
      impl->acceptor.close(ignored);
      impl->accept_retry.cancel();
      const auto sessions = impl->sessions;  // close() erases from the set
      for (const auto& session : sessions) session->close(nullptr);
      impl->history.clear();
    });
  }
  detail::join_io_thread(impl->thread);
}

std::uint16_t TcpEventServer::port() const { return impl_->port; }

std::size_t TcpEventServer::clients() const { return impl_->client_count.load(); }

std::vector<TcpDisconnect> TcpEventServer::disconnects() const {
  std::lock_guard lock(impl_->disconnects_mutex);
  return impl_->disconnects;
}

}  // namespace mocapseg::sinks
