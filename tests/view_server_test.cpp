// The live view's server (ViewServer) on real loopback sockets: the page over HTTP, updates over a
// WebSocket spoken by a minimal client written here (RFC 6455: what a browser sends and parses),
// late pages, sidecar downloads, and a page that never reads being dropped while a LiveSession on
// 13_30 keeps going. Every loop is bounded; the only timeouts are generous hang guards.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "data_paths.hpp"
#include "loopback_socket.hpp"
#include "mocapseg/acclaim.hpp"
#include "mocapseg/frame_source.hpp"
#include "mocapseg/runtime/live_session.hpp"
#include "mocapseg/sinks/event_line.hpp"
#include "mocapseg/sinks/sidecar.hpp"
#include "mocapseg/sinks/view_server.hpp"

namespace mocapseg::sinks {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

bool wait_until(const std::function<bool()>& pred, std::chrono::milliseconds limit = 20s) {
  const auto deadline = Clock::now() + limit;
  while (!pred()) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

/// A blocking TCP connection to 127.0.0.1 with bounded reads.
class Connection {
 public:
  explicit Connection(std::uint16_t port, int receive_buffer = 0)
      : fd_(testing::connect_loopback(port, receive_buffer)) {}
  ~Connection() { ::close(fd_); }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  void send(const std::string& text) const {
    ASSERT_EQ(::send(fd_, text.data(), text.size(), MSG_NOSIGNAL),
              static_cast<ssize_t>(text.size()));
  }

  /// Appends what arrives to `buffer` until `done(buffer)`, the peer closes or `limit` passes.
  bool read_until(std::string& buffer, const std::function<bool(const std::string&)>& done,
                  std::chrono::milliseconds limit = 10s) const {
    const auto deadline = Clock::now() + limit;
    while (!done(buffer)) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left <= 0) return false;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left)) <= 0) return false;
      char chunk[1 << 16];
      const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
      if (n <= 0) return done(buffer);
      buffer.append(chunk, static_cast<std::size_t>(n));
    }
    return true;
  }

 private:
  int fd_ = -1;
};

struct HttpReply {
  int status = 0;
  std::string head, body;
};

HttpReply http_get(std::uint16_t port, const std::string& target, const std::string& extra = "") {
  Connection c(port);
  c.send("GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
         "\r\nConnection: close\r\n" + extra + "\r\n");
  std::string raw;
  c.read_until(raw, [](const std::string&) { return false; }, 5s);  // to EOF
  HttpReply reply;
  const std::size_t end = raw.find("\r\n\r\n");
  if (raw.size() < 12 || end == std::string::npos) return reply;
  reply.status = std::stoi(raw.substr(9, 3));
  reply.head = raw.substr(0, end);
  reply.body = raw.substr(end + 4);
  return reply;
}

/// A WebSocket client as a page is one: upgrade on /ws, then unmasked text frames from the server.
class PageClient {
 public:
  explicit PageClient(std::uint16_t port, int receive_buffer = 0)
      : connection_(port, receive_buffer) {
    connection_.send("GET /ws HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
                     "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                     "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                     "Sec-WebSocket-Version: 13\r\n\r\n");
    connection_.read_until(buffer_, [](const std::string& b) {
      return b.find("\r\n\r\n") != std::string::npos;
    });
    const std::size_t end = buffer_.find("\r\n\r\n");
    upgraded_ = buffer_.starts_with("HTTP/1.1 101") && end != std::string::npos;
    buffer_.erase(0, end == std::string::npos ? buffer_.size() : end + 4);
  }

  [[nodiscard]] bool upgraded() const { return upgraded_; }

  /// The next text message, parsed; nothing if none comes within `limit` or the server closes.
  std::optional<json> next(std::chrono::milliseconds limit = 10s) {
    std::string message;
    const auto deadline = Clock::now() + limit;
    for (;;) {
      std::optional<Frame> frame;
      connection_.read_until(
          buffer_, [&](const std::string& b) { return (frame = parse(b)).has_value(); },
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()));
      if (!frame) return std::nullopt;
      if (frame->opcode == 0x8) return std::nullopt;  // close
      message += buffer_.substr(frame->header, frame->length);
      buffer_.erase(0, frame->header + frame->length);
      if (frame->fin && frame->opcode != 0x9 && frame->opcode != 0xA) return json::parse(message);
    }
  }

  /// Messages until one satisfies `pred` (returned) or `limit` passes.
  std::optional<json> until(const std::function<bool(const json&)>& pred,
                            std::chrono::milliseconds limit = 10s) {
    const auto deadline = Clock::now() + limit;
    while (Clock::now() < deadline) {
      const auto message = next(std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - Clock::now()));
      if (!message) return std::nullopt;
      if (pred(*message)) return message;
    }
    return std::nullopt;
  }

 private:
  struct Frame {
    bool fin = false;
    int opcode = 0;
    std::size_t header = 0, length = 0;
  };

  /// A complete frame at the front of `b`, if one is there.
  static std::optional<Frame> parse(const std::string& b) {
    if (b.size() < 2) return std::nullopt;
    const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(b[i]); };
    Frame f;
    f.fin = (byte(0) & 0x80) != 0;
    f.opcode = byte(0) & 0x0F;
    f.length = byte(1) & 0x7F;
    f.header = 2;
    const std::size_t extended = f.length == 126 ? 2 : f.length == 127 ? 8 : 0;
    if (extended > 0) {
      if (b.size() < 2 + extended) return std::nullopt;
      f.length = 0;
      for (std::size_t i = 0; i < extended; ++i) f.length = (f.length << 8) | byte(2 + i);
      f.header += extended;
    }
    if (b.size() < f.header + f.length) return std::nullopt;
    return f;
  }

  Connection connection_;
  std::string buffer_;
  bool upgraded_ = false;
};

FrameTelemetry telemetry(int take, int frame) {
  FrameTelemetry t;
  t.take = take;
  t.frame = frame;
  t.latency = 50e-6;
  t.curve_frame = frame;
  t.curve_first = frame % 180;
  t.curve_second = 180 - frame % 180;
  t.joints = 3;
  for (std::size_t i = 0; i < 9; ++i) t.positions[i] = 0.1f * static_cast<float>(i);
  return t;
}

EventPtr event(const std::string& take, EventType type, int id, int frame, std::uint64_t seq) {
  BoundaryEvent e;
  e.type = type;
  e.id = id;
  e.frame = frame;
  e.emitted_at = frame + 200;
  e.pending = {frame - 10, frame + 10};
  return std::make_shared<const OutgoingEvent>(
      OutgoingEvent{seq, event_line(e, take, 0.0, seq)});
}

EventPtr end_event(const std::string& take, int frames, std::uint64_t seq) {
  const json line{{"seq", seq},
                  {"type", "end"},
                  {"take", take},
                  {"frames", frames},
                  {"segments", json::array({json{{"start", 0}, {"end", 499}},
                                            json{{"start", 500}, {"end", frames - 1}}})}};
  return std::make_shared<const OutgoingEvent>(OutgoingEvent{seq, line.dump()});
}

ViewServerOptions fast() {
  ViewServerOptions options;
  options.update_interval = 2ms;
  return options;
}

bool has_type(const json& m, const char* type) { return m.value("type", "") == type; }

// ---------------------------------------------------------------------------------------------

TEST(ViewServer, ServesThePageItsScriptAndStyleAndNothingElse) {
  ViewServer server;
  const HttpReply page = http_get(server.port(), "/");
  EXPECT_EQ(page.status, 200);
  EXPECT_NE(page.head.find("text/html"), std::string::npos);
  EXPECT_NE(page.body.find("<script src=\"/view.js\">"), std::string::npos);
  EXPECT_EQ(page.body.find("http://"), std::string::npos) << "the page loads nothing from outside";
  EXPECT_EQ(page.body.find("https://"), std::string::npos);
  const HttpReply script = http_get(server.port(), "/view.js");
  EXPECT_EQ(script.status, 200);
  EXPECT_NE(script.head.find("text/javascript"), std::string::npos);
  EXPECT_NE(script.body.find("new WebSocket"), std::string::npos);
  EXPECT_EQ(http_get(server.port(), "/view.css").status, 200);
  EXPECT_EQ(http_get(server.port(), "/etc/passwd").status, 404);
  EXPECT_EQ(http_get(server.port(), "/sidecar/1.json").status, 404) << "no take has ended";
  EXPECT_EQ(http_get(server.port(), "/", "Origin: http://elsewhere.example\r\n").status, 403);
}

TEST(ViewServer, PageReceivesTheTakeItsFramesAndItsEvents) {
  ViewServer server("127.0.0.1", 0, fast());
  PageClient page(server.port());
  ASSERT_TRUE(page.upgraded());
  ASSERT_TRUE(wait_until([&] { return server.pages() == 1; }));

  const json curves = {{"names", {"recurrence score"}}, {"max", 6.0}, {"threshold", 2.0}};
  const int take = server.begin_take({"13_30", {-1, 0, 1}, json{{"sigma", 4}}, curves});
  for (int f = 0; f < 10; ++f) server.observe(telemetry(take, f));
  const auto start = page.until([](const json& m) { return has_type(m, "take"); });
  ASSERT_TRUE(start);
  EXPECT_EQ((*start)["take"], "13_30");
  EXPECT_EQ((*start)["parents"], json({-1, 0, 1}));
  EXPECT_EQ((*start)["curves"], curves);  // what the page draws the samples as
  const auto frames = page.until(
      [](const json& m) { return has_type(m, "frames") && m["frame"] == 9; });
  ASSERT_TRUE(frames);
  EXPECT_EQ((*frames)["pose"].size(), 9u);
  EXPECT_NEAR((*frames)["pose"][8].get<double>(), 0.8, 1e-9);
  EXPECT_EQ((*frames)["curves"].back(), json({9, 9.0, 171.0}));

  server.deliver(event("13_30", EventType::provisional, 4, 600, 1));
  const auto provisional = page.until([](const json& m) { return has_type(m, "provisional"); });
  ASSERT_TRUE(provisional);
  EXPECT_EQ((*provisional)["id"], 4);
  EXPECT_EQ((*provisional)["pending"], json({590, 610}));

  // A second take: the page is told before that take's frames.
  const int second = server.begin_take({"13_31", {-1, 0}, json::object(), json::object()});
  server.observe(telemetry(second, 0));
  const auto next = page.until([](const json& m) { return has_type(m, "take"); });
  ASSERT_TRUE(next);
  EXPECT_EQ((*next)["take"], "13_31");
}

TEST(ViewServer, LatePageGetsTheWholeTakeSoFarAndTheSidecarsDownload) {
  ViewServer server("127.0.0.1", 0, fast());
  const json params{{"sigma", 4}};
  const int take = server.begin_take({"13_30", {-1, 0, 1}, params, json::object()});
  for (int f = 0; f < 1000; f += 2) server.observe(telemetry(take, f));
  // The take is shown once the io thread has drained its first frames.
  ASSERT_TRUE(wait_until([&] {
    PageClient probe(server.port());
    return probe.until([](const json& m) { return has_type(m, "take"); }, 200ms).has_value();
  }));
  server.deliver(event("13_30", EventType::provisional, 0, 500, 1));
  server.deliver(event("13_30", EventType::refined, 0, 502, 2));
  server.deliver(event("13_29", EventType::refined, 7, 300, 3));  // another take's: not kept
  server.deliver(end_event("13_30", 1000, 4));

  std::optional<json> sidecars;
  ASSERT_TRUE(wait_until([&] {
    PageClient page(server.port());
    sidecars = page.until([](const json& m) { return has_type(m, "sidecars"); }, 200ms);
    return sidecars.has_value();
  }));

  PageClient page(server.port());
  const auto start = page.next();
  ASSERT_TRUE(start);
  EXPECT_EQ((*start)["type"], "take");
  const auto frames = page.next();
  ASSERT_TRUE(frames);
  ASSERT_EQ((*frames)["type"], "frames");
  EXPECT_EQ((*frames)["curves"].size(), 500u) << "every sample of the take, not the newest ones";
  EXPECT_EQ((*frames)["curves"].front()[0], 0);
  const auto events = page.next();
  ASSERT_TRUE(events);
  ASSERT_EQ((*events)["type"], "events");
  ASSERT_EQ((*events)["events"].size(), 3u);
  EXPECT_EQ((*events)["events"][1]["type"], "refined");
  EXPECT_EQ((*events)["events"][2]["type"], "end");
  const auto files = page.next();
  ASSERT_TRUE(files);
  EXPECT_EQ((*files)["type"], "sidecars");

  const std::vector<Interval> segments{{0, 499}, {500, 999}};
  const HttpReply json_file = http_get(server.port(), (*files)["json"].get<std::string>());
  EXPECT_EQ(json_file.status, 200);
  EXPECT_EQ(json_file.body, sidecar_json("13_30", 120, segments, params)) << "the --out bytes";
  EXPECT_NE(json_file.head.find("filename=\"13_30.segments.json\""), std::string::npos);
  const HttpReply csv_file = http_get(server.port(), (*files)["csv"].get<std::string>());
  EXPECT_EQ(csv_file.status, 200);
  EXPECT_EQ(csv_file.body, sidecar_csv("13_30", 120, segments));
}

TEST(ViewServer, EventThatOvertakesItsFramesIsKeptForLatePages) {
  // A replay at --speed max published a take's first boundary before the io thread's next tick
  // had drained that take's frames, so the server did not yet show the take and kept the event
  // for no late page: the page listed the segments of the end event without that boundary.
  ViewServer server;  // the default 33 ms tick: the event comes before it
  const int take = server.begin_take({"13_30", {-1}, json::object(), json::object()});
  for (int f = 0; f < 10; ++f) server.observe(telemetry(take, f));
  server.deliver(event("13_30", EventType::provisional, 0, 181, 1));
  std::optional<json> events;
  ASSERT_TRUE(wait_until([&] {
    PageClient page(server.port());
    events = page.until([](const json& m) { return has_type(m, "events"); }, 200ms);
    return events.has_value();
  }));
  ASSERT_EQ((*events)["events"].size(), 1u);
  EXPECT_EQ((*events)["events"][0]["frame"], 181);
}

TEST(ViewServer, PageThatNeverReadsIsDroppedWhileTheSegmenterKeepsGoing) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton skeleton = read_asf(testing::data_path("cmu/13.asf"));
  const Motion motion = read_amc(testing::data_path("cmu/13_30.amc"), skeleton);
  ViewServerOptions options = fast();
  options.max_queue_messages = 8;
  options.write_timeout = 300ms;
  options.send_buffer = 4096;  // the take's updates overflow the kernel's buffers many times
  auto server = std::make_shared<ViewServer>("127.0.0.1", 0, options);
  PageClient stalled(server->port(), 4096);  // upgrades, then never reads again
  ASSERT_TRUE(stalled.upgraded());
  PageClient reader(server->port());
  ASSERT_TRUE(wait_until([&] { return server->pages() == 2; }));

  // The reader drains on its own thread, as a browser would, and keeps the newest frame number.
  std::atomic<int> newest{-1};
  std::atomic<bool> done{false};
  std::jthread reading([&] {
    while (!done.load())
      if (const auto m = reader.next(100ms); m && has_type(*m, "frames"))
        newest.store((*m)["frame"].get<int>());
  });
  struct Stop {
    std::atomic<bool>& done;
    ~Stop() { done.store(true); }  // before `reading` joins, however the test ends
  } stop{done};

  EventFanout fanout;
  runtime::SessionOptions session_options;
  session_options.overflow = OverflowPolicy::block;  // every frame processed: none lost to speed
  session_options.take = "13_30";
  session_options.observer = server;
  session_options.observe_every = 1;
  runtime::LiveSession session(skeleton, session_options, fanout);
  for (int f = 0; f < motion.frames(); ++f)
    session.on_frame({motion.channels.row(f).data(), f, steady_seconds()});
  session.finish();
  EXPECT_EQ(session.stats().frames_processed, static_cast<std::uint64_t>(motion.frames()));

  EXPECT_TRUE(wait_until([&] { return newest.load() == motion.frames() - 1; }))
      << "the reading page saw the take's last frame";

  // However fast the machine was, a page that never reads is dropped by now or soon: more
  // samples (of a take that goes on) fill its socket until its queue or its write timer gives up.
  int frame = motion.frames();
  ASSERT_TRUE(wait_until([&] {
    if (!server->disconnects().empty()) return true;
    for (int i = 0; i < 100; ++i) server->observe(telemetry(0, frame++));
    std::this_thread::sleep_for(1ms);
    return false;
  }));
  const ViewDisconnect dropped = server->disconnects().front();
  EXPECT_TRUE(dropped.reason == "queue full" || dropped.reason == "write timeout")
      << dropped.reason;
  EXPECT_EQ(server->disconnects().size(), 1u) << "the page that reads stays";
  EXPECT_EQ(server->pages(), 1u);
}

}  // namespace
}  // namespace mocapseg::sinks
