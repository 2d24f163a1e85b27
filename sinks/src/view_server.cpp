#include "mocapseg/sinks/view_server.hpp"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <mutex>
#include <set>
#include <string_view>
#include <thread>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/http/span_body.hpp>
#include <boost/beast/websocket.hpp>

#include "mocapseg/report.hpp"
#include "mocapseg/sinks/sidecar.hpp"
#include "mocapseg/spsc_ring.hpp"
#include "view_assets.hpp"

#include "asio_server.hpp"

namespace mocapseg::sinks {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using error_code = boost::system::error_code;
using detail::peer_name;
/// One serialised message, shared by every page it goes to.
using Message = std::shared_ptr<const std::string>;
using Response = http::response<http::span_body<const char>>;

/// A response and what its body points into (null for the page's static bytes).
struct Reply {
  Response response;
  Message body;
};

/// A connection that sends no (further) request, or does not take its response, is closed.
constexpr std::chrono::seconds kRequestTimeout{10};
/// Event lines kept for pages that connect late; a take has tens, a long live take hundreds.
constexpr std::size_t kMaxEvents = 1 << 14;
/// Ended takes whose sidecars stay downloadable.
constexpr std::size_t kMaxSidecars = 64;

std::string_view std_view(beast::string_view text) { return {text.data(), text.size()}; }
beast::string_view beast_view(std::string_view text) { return {text.data(), text.size()}; }

/// The page draws pixels: millimetres and tenths of a degree are plenty, and halve the bytes.
/// Dividing by a whole number gives the double nearest the decimal, which prints short.
double rounded(double value, double per_unit) { return std::round(value * per_unit) / per_unit; }

Message make_message(const nlohmann::json& json) {
  return std::make_shared<const std::string>(json_text(json));
}

struct CurveSample {
  int frame = 0;
  double first = 0, second = 0;
};

struct SidecarFiles {
  int number = 0;  ///< in the download path: a take's name may need URL escaping, a number not
  std::string take;
  Message json, csv;
};

/// The take the io thread shows: what a page that connects now is sent first.
struct ShownTake {
  int number = -1;
  TakeStart start;
  Message take_message;
  std::deque<CurveSample> curves;
  FrameTelemetry latest;
  std::vector<Message> events;
  Message sidecars;
};

/// A response whose body is `body`; `body` must outlive the write (static assets, or a sidecar
/// the caller keeps alive).
Response make_response(const http::request<http::string_body>& request, http::status status,
                       std::string_view content_type, std::string_view body) {
  Response response{status, request.version()};
  response.set(http::field::server, "mocapseg");
  response.set(http::field::content_type, beast_view(content_type));
  response.set(http::field::cache_control, "no-store");  // a rebuilt binary serves a new page
  response.set("X-Content-Type-Options", "nosniff");
  response.keep_alive(request.keep_alive());
  response.body() = {body.data(), body.size()};
  response.prepare_payload();
  return response;
}

/// A page on another site may not read the view through the operator's browser: a WebSocket
/// (or fetch) from a foreign Origin is refused.
bool same_origin(const http::request<http::string_body>& request) {
  const auto origin = request.find(http::field::origin);
  if (origin == request.end()) return true;  // not a browser page (a test, curl)
  return std_view(origin->value()) == "http://" + std::string(std_view(request[http::field::host]));
}

}  // namespace

class PageSession;
class HttpSession;

namespace detail {
struct ViewServerImpl {
  using Options = ViewServerOptions;
  explicit ViewServerImpl(Options opts)
      : options(opts),
        guard(asio::make_work_guard(io)),
        acceptor(io),
        accept_retry(io),
        tick(io),
        ring(opts.telemetry_slots, OverflowPolicy::drop_oldest) {}

  void accept();
  void schedule_tick();
  void drain_ring();
  void flush_unsent();  ///< one "frames" message with what the ring gave since the last one
  void switch_take(int number);
  void on_event(const EventPtr& event);
  void keep_sidecars(const nlohmann::json& end);
  void broadcast(const Message& message);
  /// The shown take's curve samples from index `first` on, and its newest frame.
  [[nodiscard]] Message frames_message(std::size_t first, double latency_max) const;
  [[nodiscard]] std::vector<Message> snapshot() const;
  [[nodiscard]] Reply respond(const http::request<http::string_body>& request) const;
  void page_opened();
  void page_closed(const std::shared_ptr<PageSession>& page, bool was_open,
                   const std::string& peer, const char* reason, std::size_t queued);

  const Options options;
  asio::io_context io;
  WorkGuard guard;
  tcp::acceptor acceptor;
  asio::steady_timer accept_retry, tick;
  SpscRing<FrameTelemetry> ring;  // producer: the segmenter thread of the take running
  std::thread thread;
  std::atomic<bool> stopped{false};
  std::uint16_t port = 0;
  std::atomic<std::size_t> page_count{0};

  std::mutex takes_mutex;  // begin_take()'s thread and the io thread
  std::map<int, TakeStart> started;
  int next_take = 0;

  // The io thread's.
  std::set<std::shared_ptr<HttpSession>> requests;
  std::set<std::shared_ptr<PageSession>> pages;
  ShownTake shown;
  std::size_t unsent_curves = 0;  // shown.curves' newest samples no page has been sent yet
  double unsent_latency_max = 0;
  bool unsent = false;
  std::deque<SidecarFiles> sidecars;
  int ended_takes = 0;

  mutable std::mutex disconnects_mutex;
  std::vector<ViewDisconnect> disconnects;
};
}  // namespace detail

/// One page's WebSocket: a bounded queue of shared messages, one write at a time, input discarded
/// (a page sends nothing but control frames).
class PageSession : public std::enable_shared_from_this<PageSession> {
 public:
  PageSession(detail::ViewServerImpl& server, tcp::socket socket)
      : server_(server),
        peer_(peer_name(socket)),
        ws_(std::move(socket)),
        write_timer_(server.io) {}

  void start(http::request<http::string_body> request) {
    request_ = std::move(request);
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(4096);
    ws_.async_accept(request_, [self = shared_from_this()](const error_code& ec) {
      if (self->closed_) return;
      if (ec) {
        self->close(nullptr);
        return;
      }
      self->open_ = true;
      self->server_.page_opened();
      for (Message& m : self->server_.snapshot()) self->queue_.push_back(std::move(m));
      // The snapshot does not count against max_queue_messages: it is what the page asked for.
      self->snapshot_left_ = self->queue_.size();
      self->write_next();
      self->read_discard();
    });
  }

  void offer(const Message& message) {
    if (!open_ || closed_) return;
    if (queue_.size() - snapshot_left_ >= server_.options.max_queue_messages) {
      close("queue full");
      return;
    }
    queue_.push_back(message);
    write_next();
  }

  /// reason null: the page left or the server stops (not a disconnect worth reporting).
  void close(const char* reason) {
    if (closed_) return;
    closed_ = true;
    error_code ignored;
    beast::get_lowest_layer(ws_).shutdown(tcp::socket::shutdown_both, ignored);
    beast::get_lowest_layer(ws_).close(ignored);
    write_timer_.cancel();
    const std::size_t queued = queue_.size();
    queue_.clear();
    server_.page_closed(shared_from_this(), open_, peer_, reason, queued);
  }

 private:
  void read_discard() {
    ws_.async_read(input_, [self = shared_from_this()](const error_code& ec, std::size_t) {
      if (self->closed_) return;
      if (ec) {
        self->close(nullptr);
        return;
      }
      self->input_.clear();
      self->read_discard();
    });
  }

  void write_next() {
    if (!open_ || closed_ || writing_ || queue_.empty()) return;
    writing_message_ = std::move(queue_.front());
    queue_.pop_front();
    if (snapshot_left_ > 0) --snapshot_left_;
    writing_ = true;
    const std::uint64_t generation = ++write_generation_;
    write_timer_.expires_after(server_.options.write_timeout);
    write_timer_.async_wait([self = shared_from_this(), generation](const error_code& ec) {
      // A timer that fired as the write completed must not close the next write's page.
      if (ec || !self->writing_ || generation != self->write_generation_) return;
      self->close("write timeout");
    });
    ws_.text(true);
    ws_.async_write(asio::buffer(*writing_message_),
                    [self = shared_from_this()](const error_code& ec, std::size_t) {
                      self->writing_ = false;
                      self->writing_message_.reset();
                      if (self->closed_) return;
                      if (ec) {
                        self->close(nullptr);
                        return;
                      }
                      self->write_timer_.cancel();
                      self->write_next();
                    });
  }

  detail::ViewServerImpl& server_;
  const std::string peer_;
  websocket::stream<tcp::socket> ws_;
  asio::steady_timer write_timer_;
  http::request<http::string_body> request_;  // the upgrade, alive until the handshake ends
  beast::flat_buffer input_;
  std::deque<Message> queue_;
  std::size_t snapshot_left_ = 0;  // queue_'s front messages that are the connect snapshot
  Message writing_message_;
  bool open_ = false, closed_ = false, writing_ = false;
  std::uint64_t write_generation_ = 0;
};

/// One HTTP connection until it upgrades to a page's WebSocket or closes: requests answered in
/// turn (keep-alive), each within kRequestTimeout.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(detail::ViewServerImpl& server, tcp::socket socket)
      : server_(server), socket_(std::move(socket)), timer_(server.io) {}

  void start() { read(); }

  void close() {
    if (closed_) return;
    closed_ = true;
    error_code ignored;
    socket_.shutdown(tcp::socket::shutdown_both, ignored);
    socket_.close(ignored);
    timer_.cancel();
    server_.requests.erase(shared_from_this());
  }

 private:
  void arm_timer() {
    timer_.expires_after(kRequestTimeout);
    timer_.async_wait([self = shared_from_this()](const error_code& ec) {
      if (!ec) self->close();
    });
  }

  void read() {
    request_ = {};
    arm_timer();
    http::async_read(socket_, buffer_, request_,
                     [self = shared_from_this()](const error_code& ec, std::size_t) {
                       if (self->closed_) return;
                       if (ec) {
                         self->close();
                         return;
                       }
                       self->on_request();
                     });
  }

  void on_request() {
    if (websocket::is_upgrade(request_) && request_.target() == "/ws" && same_origin(request_)) {
      timer_.cancel();
      closed_ = true;  // the socket is the page's now
      auto page = std::make_shared<PageSession>(server_, std::move(socket_));
      server_.pages.insert(page);
      page->start(std::move(request_));
      server_.requests.erase(shared_from_this());
      return;
    }
    auto reply = std::make_shared<Reply>(server_.respond(request_));
    arm_timer();
    http::async_write(socket_, reply->response,
                      [self = shared_from_this(), reply](const error_code& ec, std::size_t) {
                        if (self->closed_) return;
                        if (ec || reply->response.need_eof()) {
                          self->close();
                          return;
                        }
                        self->read();
                      });
  }

  detail::ViewServerImpl& server_;
  tcp::socket socket_;
  asio::steady_timer timer_;
  beast::flat_buffer buffer_;
  http::request<http::string_body> request_;
  bool closed_ = false;
};

// ---- io thread ----------------------------------------------------------------------------------

void detail::ViewServerImpl::accept() {
  acceptor.async_accept([this](const error_code& ec, tcp::socket socket) {
    if (!take_accepted(ec, socket, stopped, accept_retry, "mocapseg-view", [this] { accept(); }))
      return;
    error_code ignored;
    if (options.send_buffer > 0)
      socket.set_option(asio::socket_base::send_buffer_size(options.send_buffer), ignored);
    auto session = std::make_shared<HttpSession>(*this, std::move(socket));
    requests.insert(session);
    session->start();
    accept();
  });
}

void detail::ViewServerImpl::schedule_tick() {
  tick.expires_after(options.update_interval);
  tick.async_wait([this](const error_code& ec) {
    if (ec || stopped.load()) return;
    drain_ring();
    schedule_tick();
  });
}

void detail::ViewServerImpl::drain_ring() {
  FrameTelemetry sample;
  while (ring.try_pop(sample)) {
    if (sample.take != shown.number) {
      flush_unsent();
      switch_take(sample.take);
    }
    if (sample.curve_frame >= 0 &&
        (shown.curves.empty() || sample.curve_frame > shown.curves.back().frame)) {
      shown.curves.push_back({sample.curve_frame, sample.curve_first, sample.curve_second});
      if (shown.curves.size() > options.history_samples) shown.curves.pop_front();
      unsent_curves = std::min(unsent_curves + 1, shown.curves.size());
    }
    unsent_latency_max = unsent ? std::max(unsent_latency_max, sample.latency) : sample.latency;
    unsent = true;
    shown.latest = sample;
  }
  flush_unsent();
}

void detail::ViewServerImpl::flush_unsent() {
  // Nobody watching: nothing to serialise (a late page gets the history in its snapshot).
  if (unsent && !pages.empty())
    broadcast(frames_message(shown.curves.size() - unsent_curves, unsent_latency_max));
  unsent = false;
  unsent_curves = 0;
}

void detail::ViewServerImpl::switch_take(int number) {
  ShownTake next;
  next.number = number;
  {
    std::lock_guard lock(takes_mutex);
    if (const auto it = started.find(number); it != started.end()) next.start = it->second;
    started.erase(started.begin(), started.upper_bound(number - 1));  // earlier ones are over
  }
  next.take_message = make_message({{"type", "take"},
                                    {"take", next.start.take},
                                    {"fps", options.fps},
                                    {"parents", next.start.parents},
                                    {"curves", next.start.curves}});
  shown = std::move(next);
  broadcast(shown.take_message);
}

void detail::ViewServerImpl::on_event(const EventPtr& event) {
  // The frames before an event were in the ring before it was published: take them first, or
  // the first events of a take (a fast replay's) would arrive before the take is shown.
  drain_ring();
  nlohmann::json line;
  try {
    line = nlohmann::json::parse(event->line);
  } catch (const nlohmann::json::exception&) {
    return;  // not an event line: nothing a page could draw
  }
  // Aliasing: the page gets the fan-out's own bytes, not a copy.
  const Message message(event, &event->line);
  // A take's last events may arrive after the next take's first frames: they belong to the take
  // they name, which the pages no longer show.
  const bool shown_take = line.value("take", std::string()) == shown.start.take;
  if (shown_take && shown.events.size() < kMaxEvents) shown.events.push_back(message);
  broadcast(message);
  if (line.value("type", std::string()) != "end") return;
  try {
    keep_sidecars(line);
  } catch (const std::exception& e) {  // an end line without segments: nothing to download
    std::fprintf(stderr, "mocapseg-view: no sidecars: %s\n", e.what());
  }
}

void detail::ViewServerImpl::keep_sidecars(const nlohmann::json& end) {
  const std::string take = end.value("take", std::string());
  const std::vector<Interval> segments = segments_from_json(end);
  SidecarFiles files{++ended_takes, take,
                     std::make_shared<const std::string>(
                         sidecar_json(take, options.fps, segments, shown.start.params)),
                     std::make_shared<const std::string>(sidecar_csv(take, options.fps, segments))};
  const std::string path = "/sidecar/" + std::to_string(files.number);
  const Message message = make_message(
      {{"type", "sidecars"}, {"take", take}, {"json", path + ".json"}, {"csv", path + ".csv"}});
  sidecars.push_back(std::move(files));
  if (sidecars.size() > kMaxSidecars) sidecars.pop_front();
  if (take == shown.start.take) shown.sidecars = message;
  broadcast(message);
}

void detail::ViewServerImpl::broadcast(const Message& message) {
  // offer() may close (and erase) that page: advance before calling it.
  for (auto it = pages.begin(); it != pages.end();) {
    const std::shared_ptr<PageSession> page = *it++;
    page->offer(message);
  }
}

Message detail::ViewServerImpl::frames_message(std::size_t first, double latency_max) const {
  const std::deque<CurveSample>& curves = shown.curves;
  const FrameTelemetry& t = shown.latest;
  nlohmann::json samples = nlohmann::json::array();
  for (std::size_t i = first; i < curves.size(); ++i)
    samples.push_back(
        {curves[i].frame, rounded(curves[i].first, 1000), rounded(curves[i].second, 1000)});
  nlohmann::json pose = nlohmann::json::array();
  for (int i = 0; i < 3 * std::min(t.joints, FrameTelemetry::kMaxJoints); ++i)
    pose.push_back(rounded(t.positions[static_cast<std::size_t>(i)], 1000));
  return make_message({{"type", "frames"},
                       {"take", shown.start.take},
                       {"frame", t.frame},
                       {"latency_us", rounded(t.latency * 1e6, 10)},
                       {"latency_max_us", rounded(latency_max * 1e6, 10)},
                       {"dropped", t.dropped},
                       {"view_dropped", ring.dropped()},
                       {"curves", std::move(samples)},
                       {"pose", std::move(pose)}});
}

std::vector<Message> detail::ViewServerImpl::snapshot() const {
  std::vector<Message> messages;
  if (shown.number < 0) return messages;  // no frame yet: the page waits for "take"
  messages.push_back(shown.take_message);
  // Every sample so far, the unsent ones too: the next tick's message repeats those, and the
  // page keeps one sample per frame.
  messages.push_back(frames_message(0, shown.latest.latency));
  std::string events = R"({"type":"events","events":[)";
  for (std::size_t i = 0; i < shown.events.size(); ++i) {
    if (i > 0) events += ',';
    events += *shown.events[i];
  }
  events += "]}";
  messages.push_back(std::make_shared<const std::string>(std::move(events)));
  if (shown.sidecars) messages.push_back(shown.sidecars);
  return messages;
}

Reply detail::ViewServerImpl::respond(const http::request<http::string_body>& request) const {
  constexpr std::string_view text = "text/plain; charset=utf-8";
  if (request.method() != http::verb::get)
    return {make_response(request, http::status::method_not_allowed, text, "GET only\n"), {}};
  if (!same_origin(request))
    return {make_response(request, http::status::forbidden, text, "foreign origin\n"), {}};
  const std::string_view whole = std_view(request.target());
  const std::string_view target = whole.substr(0, whole.find('?'));
  for (const WebAsset& asset : web_assets())
    if (asset.path == target)
      return {make_response(request, http::status::ok, asset.content_type, asset.body), {}};
  constexpr std::string_view prefix = "/sidecar/";
  if (target.starts_with(prefix)) {
    for (const SidecarFiles& files : sidecars) {
      const std::string base = std::string(prefix) + std::to_string(files.number);
      const bool json = target == base + ".json";
      if (!json && target != base + ".csv") continue;
      const Message& body = json ? files.json : files.csv;
      Response response = make_response(
          request, http::status::ok, json ? "application/json" : "text/csv; charset=utf-8", *body);
      response.set(http::field::content_disposition,
                   "attachment; filename=\"" + take_file_name(files.take) + ".segments." +
                       (json ? "json" : "csv") + "\"");
      return {std::move(response), body};
    }
  }
  return {make_response(request, http::status::not_found, text, "not found\n"), {}};
}

void detail::ViewServerImpl::page_opened() { page_count.fetch_add(1); }

void detail::ViewServerImpl::page_closed(const std::shared_ptr<PageSession>& page, bool was_open,
                                         const std::string& peer, const char* reason,
                                         std::size_t queued) {
  pages.erase(page);
  if (was_open) page_count.fetch_sub(1);
  if (reason == nullptr) return;
  std::fprintf(stderr, "mocapseg-view: disconnected %s: %s (%zu messages queued)\n", peer.c_str(),
               reason, queued);
  std::lock_guard lock(disconnects_mutex);
  disconnects.push_back({peer, reason});
}

// ---- public API -------------------------------------------------------------------------------

ViewServer::ViewServer(const std::string& host, std::uint16_t port, Options options)
    : impl_(std::make_unique<detail::ViewServerImpl>(options)) {
  impl_->port = detail::listen_on(impl_->acceptor, host, port);
  impl_->accept();
  impl_->schedule_tick();
  impl_->thread = detail::run_io_thread(impl_->io, "mocapseg-view");
}

ViewServer::~ViewServer() { stop(); }

void ViewServer::deliver(const EventPtr& event) noexcept {
  if (impl_->stopped.load()) return;
  detail::ViewServerImpl* impl = impl_.get();
  detail::post_or_drop(impl->io, [impl, event] { impl->on_event(event); });
}

int ViewServer::begin_take(const TakeStart& start) {
  std::lock_guard lock(impl_->takes_mutex);
  const int number = impl_->next_take++;
  impl_->started.emplace(number, start);
  return number;
}

void ViewServer::observe(const FrameTelemetry& telemetry) noexcept {
  // drop_oldest: a stalled io thread costs the view samples, never the segmenter time.
  if (!impl_->stopped.load(std::memory_order_relaxed)) (void)impl_->ring.push(telemetry);
}

void ViewServer::stop() noexcept {
  detail::ViewServerImpl* impl = impl_.get();
  if (!impl->stopped.exchange(true)) {
    detail::post_shutdown(impl->io, impl->guard, [impl] {
      error_code ignored;
      impl->acceptor.close(ignored);
      impl->accept_retry.cancel();
      impl->tick.cancel();
      const auto requests = impl->requests;  // close() erases from the sets
      for (const auto& request : requests) request->close();
      const auto pages = impl->pages;
      for (const auto& page : pages) page->close(nullptr);
    });
  }
  detail::join_io_thread(impl->thread);
}

std::uint16_t ViewServer::port() const { return impl_->port; }

std::size_t ViewServer::pages() const { return impl_->page_count.load(); }

std::vector<ViewDisconnect> ViewServer::disconnects() const {
  std::lock_guard lock(impl_->disconnects_mutex);
  return impl_->disconnects;
}

}  // namespace mocapseg::sinks
