// Event sinks: wire format, fan-out, crash-safe log, TCP server (real loopback sockets), OSC.
// Network tests connect to 127.0.0.1 on ephemeral ports only; every loop is bounded in count and
// time, and the only timeouts are generous ones that fail a hung test.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/stat.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <future>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "loopback_socket.hpp"
#include "mocapseg/report.hpp"
#include "mocapseg/sinks/event_line.hpp"
#include "mocapseg/sinks/event_log.hpp"
#include "mocapseg/sinks/fanout.hpp"
#include "mocapseg/sinks/live_clips.hpp"
#include "mocapseg/sinks/osc.hpp"
#include "mocapseg/sinks/sidecar.hpp"
#include "mocapseg/sinks/tcp_server.hpp"

namespace mocapseg::sinks {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

BoundaryEvent make_event(int i, EventType type = EventType::refined) {
  BoundaryEvent e;
  e.type = type;
  e.id = i;
  e.frame = 1000 + i;
  e.emitted_at = 1240 + i;
  e.pending = {990 + i, 1010 + i};
  e.captured_at = 10.5 + i;
  return e;
}

/// Polls pred until it holds or `limit` passes (a hang guard, not a timing assertion).
bool wait_until(const std::function<bool()>& pred, std::chrono::milliseconds limit = 10s) {
  const auto deadline = Clock::now() + limit;
  while (!pred()) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

std::uint64_t seq_of(const std::string& line) {
  return nlohmann::json::parse(line).at("seq").get<std::uint64_t>();
}

class CollectingSink : public EventSink {
 public:
  void deliver(const EventPtr& event) noexcept override {
    std::lock_guard lock(mutex_);
    events_.push_back(*event);
  }
  std::vector<OutgoingEvent> events() const {
    std::lock_guard lock(mutex_);
    return events_;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<OutgoingEvent> events_;
};

/// A blocking POSIX TCP client on 127.0.0.1 that splits what it receives into lines.
class LineClient {
 public:
  explicit LineClient(std::uint16_t port, int receive_buffer = 0)
      : fd_(testing::connect_loopback(port, receive_buffer)) {}
  ~LineClient() {
    if (fd_ >= 0) ::close(fd_);
  }
  LineClient(const LineClient&) = delete;
  LineClient& operator=(const LineClient&) = delete;

  void send(const std::string& text) const {
    ASSERT_EQ(::send(fd_, text.data(), text.size(), MSG_NOSIGNAL),
              static_cast<ssize_t>(text.size()));
  }

  std::uint16_t local_port() const {
    sockaddr_in addr{};
    socklen_t len = sizeof addr;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    return ntohs(addr.sin_port);
  }

  /// Up to `count` lines; fewer only if `limit` passes or the server closes.
  std::vector<std::string> read_lines(std::size_t count, std::chrono::milliseconds limit = 10s) {
    std::vector<std::string> lines;
    const auto deadline = Clock::now() + limit;
    while (lines.size() < count) {
      const std::size_t newline = pending_.find('\n');
      if (newline != std::string::npos) {
        lines.push_back(pending_.substr(0, newline));
        pending_.erase(0, newline + 1);
        continue;
      }
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left <= 0) break;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left)) <= 0) break;
      char buffer[1 << 16];
      const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
      if (n <= 0) break;
      pending_.append(buffer, static_cast<std::size_t>(n));
    }
    return lines;
  }

 private:
  int fd_ = -1;
  std::string pending_;
};

std::filesystem::path temp_log(const std::string& name) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("mocapseg_sinks_" + std::to_string(::getpid()) + "_" + name + ".jsonl");
  std::filesystem::remove(path);
  return path;
}

// ---------------------------------------------------------------------------------------------
// Wire format

TEST(EventSinks, EventLineRoundTripsThroughJson) {
  const BoundaryEvent e = make_event(7, EventType::provisional);
  const std::string line = event_line(e, "13_30", 1700000000.25, 42);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  const auto j = nlohmann::json::parse(line);
  EXPECT_EQ(j.at("seq").get<std::uint64_t>(), 42u);
  EXPECT_EQ(j.at("type"), "provisional");
  EXPECT_EQ(j.at("id"), 7);
  EXPECT_EQ(j.at("frame"), 1007);
  EXPECT_EQ(j.at("emitted_at"), 1247);
  EXPECT_EQ(j.at("pending"), nlohmann::json::array({997, 1017}));
  EXPECT_EQ(j.at("take"), "13_30");
  EXPECT_DOUBLE_EQ(j.at("captured_at").get<double>(), 17.5);
  EXPECT_DOUBLE_EQ(j.at("emitted_wall").get<double>(), 1700000000.25);
  EXPECT_FALSE(j.contains("frames"));
  EXPECT_EQ(line.rfind("{\"seq\":42,\"type\":", 0), 0u) << line;  // seq first, then type

  // The fan-out's stamp gives the same bytes as building the line with its seq.
  EXPECT_EQ(stamp_seq(event_line(e, "13_30", 1700000000.25), 42), line);

  BoundaryEvent end;
  end.type = EventType::end;
  EXPECT_THROW((void)event_line(end, "13_30", 1.0, 1), std::invalid_argument);  // end_line's
}

// One end line for every command that segments a take: eval reads its rate and segments.
TEST(EventSinks, EndLineCarriesTheTakesSegmentationAndRate) {
  const std::string line =
      end_line({"13_30", 1233, 60, {{0, 600}, {601, 1232}}, 3, nlohmann::json{{"history", 1800}}});
  EXPECT_EQ(line.rfind("{\"type\":\"end\",", 0), 0u) << line;  // type first, as every line
  const auto j = nlohmann::json::parse(line);
  EXPECT_EQ(j.at("take"), "13_30");
  EXPECT_EQ(j.at("frames"), 1233);
  EXPECT_EQ(j.at("fps"), 60.0);
  EXPECT_EQ(j.at("dropped"), 3);
  EXPECT_EQ(segments_from_json(j), (std::vector<Interval>{{0, 600}, {601, 1232}}));
  EXPECT_EQ(j.at("params").at("history"), 1800);
  EXPECT_FALSE(j.contains("seq"));  // the fan-out stamps it
}

// ---------------------------------------------------------------------------------------------
// Fan-out

TEST(EventSinks, FanoutNumbersFromOneAndDeliversTheSameStreamToEverySink) {
  auto a = std::make_shared<CollectingSink>();
  auto b = std::make_shared<CollectingSink>();
  EventFanout fanout;
  fanout.add_sink(a);
  fanout.add_sink(b);
  for (int i = 0; i < 100; ++i)
    EXPECT_EQ(fanout.publish(make_event(i), "t", 1.0), static_cast<std::uint64_t>(i) + 1);
  fanout.stop();  // delivers everything queued
  EXPECT_EQ(fanout.publish(make_event(0), "t", 1.0), 0u);
  const auto ea = a->events();
  const auto eb = b->events();
  ASSERT_EQ(ea.size(), 100u);
  ASSERT_EQ(eb.size(), 100u);
  for (std::size_t i = 0; i < ea.size(); ++i) {
    EXPECT_EQ(ea[i].seq, i + 1);
    EXPECT_EQ(seq_of(ea[i].line), i + 1);
    EXPECT_EQ(ea[i].line, eb[i].line);
  }
}

TEST(EventSinks, FanoutPublishNeverWaitsForABlockedSink) {
  // One sink blocks in deliver() until released; publish() must still return every time (this
  // test would hang otherwise), dropping beyond the backlog bound, while the other sink gets all.
  class BlockingSink : public EventSink {
   public:
    explicit BlockingSink(std::shared_future<void> release) : release_(std::move(release)) {}
    void deliver(const EventPtr&) noexcept override {
      release_.wait();
      ++delivered;
    }
    std::atomic<int> delivered{0};

   private:
    std::shared_future<void> release_;
  };
  std::promise<void> release;
  auto blocked = std::make_shared<BlockingSink>(release.get_future().share());
  auto fast = std::make_shared<CollectingSink>();
  EventFanout fanout(FanoutOptions{.max_backlog = 100, .first_seq = 1});
  fanout.add_sink(blocked);
  fanout.add_sink(fast);
  for (int i = 0; i < 1000; ++i) {
    fanout.publish(make_event(i), "t", 1.0);
    // Paced for the fast sink only, so its backlog never overflows; the blocked one's does.
    if ((i + 1) % 50 == 0) {
      ASSERT_TRUE(wait_until([&] { return fast->events().size() == std::size_t(i) + 1; }));
    }
  }
  EXPECT_EQ(fanout.last_seq(), 1000u);
  EXPECT_EQ(fast->events().size(), 1000u);
  EXPECT_GT(fanout.dropped(), 0u);  // the blocked sink's backlog overflowed
  release.set_value();
  fanout.stop();
  EXPECT_GT(blocked->delivered.load(), 0);
  EXPECT_LE(blocked->delivered.load(), 200);  // two backlogs: one taken, one queued
  EXPECT_EQ(fast->events().size(), 1000u);
}

TEST(EventSinks, JsonLinesSinkWritesOneLinePerEvent) {
  std::ostringstream out;
  {
    EventFanout fanout;
    fanout.add_sink(std::make_shared<JsonLinesSink>(out));
    for (int i = 0; i < 3; ++i) fanout.publish(make_event(i), "t", 1.0);
  }  // destructor stops: everything delivered
  std::istringstream in(out.str());
  std::string line;
  std::uint64_t expected = 1;
  while (std::getline(in, line)) EXPECT_EQ(seq_of(line), expected++);
  EXPECT_EQ(expected, 4u);
}

// ---------------------------------------------------------------------------------------------
// Event log

TEST(EventSinks, EventLogCreatesItsMissingFolders) {
  const auto folder = std::filesystem::temp_directory_path() / "mocapseg_log_folders";
  std::filesystem::remove_all(folder);
  const auto path = folder / "takes" / "a.events.jsonl";
  {
    EventLogSink log(path.string());
    log.deliver(std::make_shared<const OutgoingEvent>(
        OutgoingEvent{1, event_line(make_event(1), "t", 1.0, 1)}));
  }
  EXPECT_EQ(EventLogSink::read_file(path.string(), 0).size(), 1u);
  // A folder that cannot be made is still an error naming it, not a crash.
  std::ofstream(folder / "file") << "x";
  EXPECT_THROW(EventLogSink((folder / "file" / "b.jsonl").string()), std::exception);
}

// --events appends only to its own logs: any other file is refused untouched (its last line
// is not cut off as torn), and so is a device or a FIFO, which would be read for ever or block.
TEST(EventSinks, AnEventLogRefusesFilesItDidNotWrite) {
  const auto expect_refused = [](const std::filesystem::path& path, const std::string& named) {
    try {
      EventLogSink log(path.string());
      ADD_FAILURE() << path << " taken as an event log";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(named), std::string::npos) << e.what();
    }
  };
  const auto notes = temp_log("notes");
  const std::string text = "line 1\nline 2 with no newline";
  std::ofstream(notes, std::ios::binary) << text;
  expect_refused(notes, notes.string() + ":1: not a line of a mocapseg event log");
  std::ifstream kept(notes, std::ios::binary);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(kept), {}), text);

  const auto fifo = temp_log("fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  expect_refused(fifo, "is not a regular file");
  std::filesystem::remove(fifo);

  const auto full = temp_log("full");  // numbered to the end: the next seq would wrap to 0
  std::ofstream(full) << "{\"seq\":18446744073709551615,\"type\":\"end\"}\n";
  expect_refused(full, "the log's last seq is the largest there is");

  const auto torn = temp_log("torn_only");  // a crash in the first write is still its own log
  std::ofstream(torn) << "{\"seq\":1,\"type\":\"prov";
  EXPECT_EQ(EventLogSink(torn.string()).last_seq(), 0u);
}

TEST(EventSinks, EventLogSkipsATornLastLineAndRepairsItOnReopen) {
  const auto path = temp_log("torn");
  constexpr int kEvents = 20;
  {
    EventLogSink log(path.string(), EventLogOptions{.fsync = true});
    for (int i = 1; i <= kEvents; ++i)
      log.deliver(std::make_shared<const OutgoingEvent>(
          OutgoingEvent{static_cast<std::uint64_t>(i),
                        event_line(make_event(i), "t", 1.0, static_cast<std::uint64_t>(i))}));
    EXPECT_EQ(log.last_seq(), static_cast<std::uint64_t>(kEvents));

    // A crash in the middle of the next write(2): half a line, no newline.
    const std::string next = event_line(make_event(kEvents + 1), "t", 1.0, kEvents + 1);
    const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::write(fd, next.data(), next.size() / 2), static_cast<ssize_t>(next.size() / 2));
    ::close(fd);

    const auto events = log.read_since(0);
    ASSERT_EQ(events.size(), static_cast<std::size_t>(kEvents));
    for (int i = 0; i < kEvents; ++i) {
      EXPECT_EQ(events[static_cast<std::size_t>(i)].seq, static_cast<std::uint64_t>(i) + 1);
      EXPECT_EQ(seq_of(events[static_cast<std::size_t>(i)].line),
                static_cast<std::uint64_t>(i) + 1);
    }
    const auto tail = log.read_since(15);
    ASSERT_EQ(tail.size(), 5u);
    EXPECT_EQ(tail.front().seq, 16u);
    EXPECT_EQ(tail.back().seq, 20u);

    // On disk: every newline-terminated line parses; only the unterminated tail does not.
    std::ifstream in(path);
    std::stringstream all;
    all << in.rdbuf();
    const std::string data = all.str();
    std::size_t start = 0, complete = 0;
    for (std::size_t nl; (nl = data.find('\n', start)) != std::string::npos; start = nl + 1) {
      EXPECT_FALSE(
          nlohmann::json::parse(data.substr(start, nl - start), nullptr, false).is_discarded());
      ++complete;
    }
    EXPECT_EQ(complete, static_cast<std::size_t>(kEvents));
    EXPECT_TRUE(nlohmann::json::parse(data.substr(start), nullptr, false).is_discarded());
  }
  {
    // The restarted process cuts the torn line off, continues numbering, and its lines parse.
    EventLogSink log(path.string());
    EXPECT_EQ(log.last_seq(), static_cast<std::uint64_t>(kEvents));
    log.deliver(std::make_shared<const OutgoingEvent>(
        OutgoingEvent{kEvents + 1, event_line(make_event(kEvents + 1), "t", 1.0, kEvents + 1)}));
    const auto events = log.read_since(0);
    ASSERT_EQ(events.size(), kEvents + 1u);
    EXPECT_EQ(events.back().seq, kEvents + 1u);
    std::ifstream in(path);
    std::string line;
    int lines = 0;
    while (std::getline(in, line)) {
      EXPECT_FALSE(nlohmann::json::parse(line, nullptr, false).is_discarded()) << line;
      ++lines;
    }
    EXPECT_EQ(lines, kEvents + 1);
  }
  std::filesystem::remove(path);
}

// ---------------------------------------------------------------------------------------------
// TCP server

TEST(EventSinks, TwoTcpSubscribersReceiveIdenticalStreams) {
  auto server = std::make_shared<TcpEventServer>("127.0.0.1", 0);
  ASSERT_NE(server->port(), 0);
  EventFanout fanout;
  fanout.add_sink(server);
  LineClient a(server->port());
  LineClient b(server->port());
  a.send("\n");  // no `since`: live at once rather than after the grace period
  // b sends nothing: its events are buffered through the grace period, none lost.
  ASSERT_TRUE(wait_until([&] { return server->clients() == 2; }));
  constexpr std::size_t kEvents = 300;
  for (std::size_t i = 0; i < kEvents; ++i)
    fanout.publish(make_event(static_cast<int>(i)), "13_30", 1.0);
  const auto la = a.read_lines(kEvents);
  const auto lb = b.read_lines(kEvents);
  ASSERT_EQ(la.size(), kEvents);
  EXPECT_EQ(la, lb);
  for (std::size_t i = 0; i < kEvents; ++i) EXPECT_EQ(seq_of(la[i]), i + 1);
  fanout.stop();
  server->stop();
  EXPECT_TRUE(server->disconnects().empty());
}

TEST(EventSinks, SinceReplaysLoggedEventsThenLiveOnesWithoutGapOrDuplicate) {
  // history 0: the replay comes from the log alone; 1024: log and history together.
  for (const std::size_t history : {std::size_t{0}, std::size_t{1024}}) {
    SCOPED_TRACE("history_lines " + std::to_string(history));
    const auto path = temp_log("since" + std::to_string(history));
    auto log = std::make_shared<EventLogSink>(path.string());
    // A long grace: the `since` line must win even on a loaded machine (it is sent at once).
    auto server = std::make_shared<TcpEventServer>(
        "127.0.0.1", 0, log, TcpServerOptions{.first_line_grace = 10s, .history_lines = history});
    EventFanout fanout;
    fanout.add_sink(log);
    fanout.add_sink(server);
    for (int i = 1; i <= 10; ++i) fanout.publish(make_event(i), "t", 1.0);
    // Events 1..10 happened before the client existed: only the log can give them back.
    ASSERT_TRUE(wait_until([&] { return log->last_seq() == 10; }));

    LineClient client(server->port());
    ASSERT_TRUE(wait_until([&] { return server->clients() == 1; }));
    client.send("since 5\n");
    // Published while the server may still be replaying: the race the dedupe by seq handles.
    for (int i = 11; i <= 15; ++i) fanout.publish(make_event(i), "t", 1.0);
    const auto lines = client.read_lines(10);
    ASSERT_EQ(lines.size(), 10u);
    for (std::size_t i = 0; i < lines.size(); ++i) EXPECT_EQ(seq_of(lines[i]), 6 + i);
    // Nothing after 15 but what comes next: a duplicate would show up before 16.
    fanout.publish(make_event(16), "t", 1.0);
    const auto next = client.read_lines(1);
    ASSERT_EQ(next.size(), 1u);
    EXPECT_EQ(seq_of(next[0]), 16u);
    fanout.stop();
    server->stop();
    std::filesystem::remove(path);
  }
}

TEST(EventSinks, SubscriberThatNeverReadsIsDisconnectedAndOthersGetEveryEvent) {
  // write_timeout long: the queue bound, not the timer, must be what cuts the non-reader.
  auto server = std::make_shared<TcpEventServer>(
      "127.0.0.1", 0, nullptr,
      TcpServerOptions{.max_queue_lines = 1024, .write_timeout = 60s, .history_lines = 0});
  EventFanout fanout;
  fanout.add_sink(server);
  LineClient reader(server->port());
  LineClient stuck(server->port(), 4096);
  reader.send("\n");
  stuck.send("\n");
  ASSERT_TRUE(wait_until([&] { return server->clients() == 2; }));

  const std::string take(140, 'x');  // ~300-byte lines
  constexpr std::size_t kChunk = 256, kMaxEvents = 200000;
  const auto deadline = Clock::now() + 60s;
  std::uint64_t published = 0, received = 0;
  bool disconnected = false;
  // Chunks paced by the reader, so its queue stays far below the bound while the stuck client's
  // grows: the bound separates a slow client from a fast one, not a burst from a trickle.
  for (int extra_chunks = 2; published < kMaxEvents && Clock::now() < deadline;) {
    for (std::size_t i = 0; i < kChunk; ++i)
      fanout.publish(make_event(static_cast<int>(published + i)), take, 1.0);
    published += kChunk;
    const auto lines = reader.read_lines(kChunk);
    ASSERT_EQ(lines.size(), kChunk) << "after " << received << " events";
    for (const std::string& line : lines) ASSERT_EQ(seq_of(line), ++received);
    if (!disconnected) disconnected = !server->disconnects().empty();
    if (disconnected && --extra_chunks == 0) break;  // the reader goes on receiving after it
  }
  ASSERT_TRUE(disconnected) << published << " events published";
  EXPECT_EQ(received, published);
  const auto gone = server->disconnects();
  ASSERT_EQ(gone.size(), 1u);
  EXPECT_EQ(gone[0].reason, "queue full");
  EXPECT_EQ(gone[0].peer, "127.0.0.1:" + std::to_string(stuck.local_port()));
  EXPECT_TRUE(wait_until([&] { return server->clients() == 1; }));
  fanout.stop();
  server->stop();
}

TEST(EventSinks, StalledWriteIsDisconnectedOnWriteTimeout) {
  auto server = std::make_shared<TcpEventServer>(
      "127.0.0.1", 0, nullptr,
      TcpServerOptions{
          .max_queue_lines = std::size_t{1} << 22, .write_timeout = 200ms, .history_lines = 0});
  EventFanout fanout;
  fanout.add_sink(server);
  LineClient stuck(server->port(), 4096);
  stuck.send("\n");
  ASSERT_TRUE(wait_until([&] { return server->clients() == 1; }));
  const std::string take(140, 'x');
  const auto deadline = Clock::now() + 60s;
  // Enough bytes to fill the kernel buffers on both ends, then the write stalls and times out.
  for (int published = 0;
       published < 200000 && server->disconnects().empty() && Clock::now() < deadline;
       published += 1000) {
    for (int i = 0; i < 1000; ++i) fanout.publish(make_event(published + i), take, 1.0);
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_TRUE(wait_until([&] { return !server->disconnects().empty(); }));
  EXPECT_EQ(server->disconnects()[0].reason, "write timeout");
  fanout.stop();
  server->stop();
}

TEST(EventSinks, ServerStopsCleanlyWithClientsConnected) {
  auto server = std::make_shared<TcpEventServer>();  // 127.0.0.1, ephemeral port
  LineClient a(server->port());
  ASSERT_TRUE(wait_until([&] { return server->clients() == 1; }));
  server->stop();
  EXPECT_TRUE(a.read_lines(1, 5s).empty());  // closed, nothing sent
  server->stop();                            // idempotent
}

// ---------------------------------------------------------------------------------------------
// OSC

using Bytes = std::vector<std::uint8_t>;

Bytes bytes_of(std::string_view text) { return Bytes(text.begin(), text.end()); }

TEST(EventSinks, OscMessageBytesFollowOsc10) {
  // The two examples of the OSC 1.0 specification, byte for byte.
  EXPECT_EQ(osc_message("/oscillator/4/frequency", 440.0f),
            (Bytes{0x2f, 0x6f, 0x73, 0x63, 0x69, 0x6c, 0x6c, 0x61, 0x74, 0x6f, 0x72,
                   0x2f, 0x34, 0x2f, 0x66, 0x72, 0x65, 0x71, 0x75, 0x65, 0x6e, 0x63,
                   0x79, 0x00, 0x2c, 0x66, 0x00, 0x00, 0x43, 0xdc, 0x00, 0x00}));
  EXPECT_EQ(
      osc_message("/foo", 1000, -1, "hello", 1.234f, 5.678f),
      (Bytes{0x2f, 0x66, 0x6f, 0x6f, 0x00, 0x00, 0x00, 0x00, 0x2c, 0x69, 0x69, 0x73, 0x66, 0x66,
             0x00, 0x00, 0x00, 0x00, 0x03, 0xe8, 0xff, 0xff, 0xff, 0xff, 0x68, 0x65, 0x6c, 0x6c,
             0x6f, 0x00, 0x00, 0x00, 0x3f, 0x9d, 0xf3, 0xb6, 0x40, 0xb5, 0xb2, 0x2d}));

  // mocapseg's boundary message, built by hand: 18-char address + 2 NULs, ",siii" + 3 NULs,
  // "refined" + 1 NUL, then id, frame, emitted_at as big-endian int32.
  Bytes boundary = bytes_of("/mocapseg/boundary");
  boundary.insert(boundary.end(), {0, 0});
  for (const std::uint8_t b : bytes_of(",siii")) boundary.push_back(b);
  boundary.insert(boundary.end(), {0, 0, 0});
  for (const std::uint8_t b : bytes_of("refined")) boundary.push_back(b);
  boundary.push_back(0);
  boundary.insert(boundary.end(), {0x00, 0x00, 0x00, 0x07});  // id 7
  boundary.insert(boundary.end(), {0x00, 0x00, 0x03, 0xef});  // frame 1007
  boundary.insert(boundary.end(), {0x00, 0x00, 0x04, 0xd7});  // emitted_at 1239
  EXPECT_EQ(boundary.size(), 48u);
  EXPECT_EQ(osc_message("/mocapseg/boundary", "refined", 7, 1007, 1239), boundary);

  // A string whose length is a multiple of 4 still gets a NUL, hence 4 of them.
  EXPECT_EQ(osc_message("/abc", "abcd"), (Bytes{'/', 'a', 'b', 'c', 0,   0,   0, 0, ',', 's',
                                                0,   0,   'a', 'b', 'c', 'd', 0, 0, 0,   0}));

  // From an event line: the same bytes as the explicit call.
  BoundaryEvent e = make_event(7);
  e.emitted_at = 1239;
  EXPECT_EQ(osc_message_for_line(event_line(e, "t", 1.0, 3)), boundary);
  EXPECT_EQ(osc_message_for_line(end_line({"t", 2465, 120, {{0, 2464}}, 0, {}})),
            (Bytes{'/', 'm', 'o', 'c', 'a', 'p', 's', 'e', 'g',  '/',  'e',  'n',
                   'd', 0,   0,   0,   ',', 'i', 0,   0,   0x00, 0x00, 0x09, 0xa1}));
  EXPECT_TRUE(osc_message_for_line("not json").empty());
}

TEST(EventSinks, OscSinkSendsTheDatagramOverLoopback) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  socklen_t len = sizeof addr;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  const std::uint16_t port = ntohs(addr.sin_port);

  auto osc = std::make_shared<OscSink>("127.0.0.1", port);
  EventFanout fanout;
  fanout.add_sink(osc);
  BoundaryEvent e = make_event(7);
  fanout.publish(e, "t", 1.0);
  fanout.publish(OutgoingEvent{0, end_line({"t", 2465, 120, {{0, 2464}}, 0, {}})});

  const auto receive = [&] {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 5000) <= 0) return Bytes{};
    Bytes buffer(2048);
    const ssize_t n = ::recv(fd, buffer.data(), buffer.size(), 0);
    buffer.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
    return buffer;
  };
  EXPECT_EQ(receive(), osc_message("/mocapseg/boundary", "refined", 7, 1007, 1247));
  EXPECT_EQ(receive(), osc_message("/mocapseg/end", 2465));
  fanout.stop();
  EXPECT_EQ(osc->sent(), 2u);
  ::close(fd);
}

/// A skeleton of one bone, the root with its six dofs.
Skeleton root_only_skeleton() {
  Skeleton skeleton;
  skeleton.source = "root.asf";
  Bone root;
  root.name = "root";
  root.dofs = {Dof::tx, Dof::ty, Dof::tz, Dof::rx, Dof::ry, Dof::rz};
  skeleton.bones = {root};
  skeleton.channels = 6;
  return skeleton;
}

/// Frame f, channel c of a take of the root-only skeleton: 10 f + c + 0.25.
ChannelRows numbered_take(int frames) {
  ChannelRows take(frames, 6);
  for (Eigen::Index f = 0; f < take.rows(); ++f)
    for (Eigen::Index c = 0; c < take.cols(); ++c)
      take(f, c) = 10.0 * static_cast<double>(f) + static_cast<double>(c) + 0.25;
  return take;
}

TEST(Clips, EachSegmentBecomesItsOwnMotionOfItsFrames) {
  const Skeleton skeleton = root_only_skeleton();
  const ChannelRows take = numbered_take(10);
  const auto folder = std::filesystem::temp_directory_path() / "mocapseg_clips_unit";
  std::filesystem::remove_all(folder);
  const auto paths = write_clips(folder.string(), "t", amc_clips(skeleton), take, {{0, 3}, {4, 9}});
  ASSERT_EQ(paths.size(), 2u);
  EXPECT_EQ(paths[1], (folder / "t.segment-1.amc").string());
  const Motion second = read_amc(paths[1], skeleton);
  ASSERT_EQ(second.frames(), 6);
  EXPECT_TRUE(second.channels == take.middleRows(4, 6));
}

TEST(Clips, ASegmentOutsideTheTakeOrAnUnwritableFolderIsAClearError) {
  const Skeleton skeleton = root_only_skeleton();
  const ChannelRows take = ChannelRows::Zero(10, 6);
  const auto folder = std::filesystem::temp_directory_path() / "mocapseg_clips_errors";
  EXPECT_THROW((void)write_clips(folder.string(), "t", amc_clips(skeleton), take, {{0, 10}}),
               std::invalid_argument);
  // A file where the folder should be.
  std::filesystem::remove_all(folder);
  std::ofstream(folder.string()) << "not a folder";
  EXPECT_THROW((void)write_clips(folder.string(), "t", amc_clips(skeleton), take, {{0, 9}}),
               std::filesystem::filesystem_error);
  std::filesystem::remove_all(folder);
}

// A take's name from the network (a trigger's) becomes one file name in its folder.
TEST(Sidecars, ATakesFileNameStaysInItsFolder) {
  EXPECT_EQ(take_file_name("walk_01"), "walk_01");
  EXPECT_EQ(take_file_name("a/b"), "a_b");
  EXPECT_EQ(take_file_name("../escaped"), ".._escaped");
  EXPECT_EQ(take_file_name("/etc/passwd"), "_etc_passwd");
  EXPECT_EQ(take_file_name("C:\\takes\\\"x\""), "C:_takes__x_");
  EXPECT_EQ(take_file_name(std::string("a\0b\n", 4)), "a_b_");
  EXPECT_EQ(take_file_name("a\x7f" "b"), "a_b");  // DEL is a control character too
  EXPECT_EQ(take_file_name(".."), "__");
  EXPECT_EQ(take_file_name("."), "_");
  EXPECT_EQ(take_file_name(""), "take");
  EXPECT_EQ(take_file_name("..x"), "..x");  // not a parent folder: a name of its own
}

// A full disk shows when a file is flushed at its close: the sidecar that failed is named, and
// its previous version stays whole (it is written beside it and renamed over it).
TEST(Sidecars, ASidecarThatCannotBeWrittenIsNamedAndLeavesItsPreviousVersion) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const auto folder = std::filesystem::temp_directory_path() / "mocapseg_sidecars_full";
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  const auto csv = folder / "t.segments.csv";
  std::ofstream(csv) << "the previous take's segments\n";
  std::filesystem::create_symlink("/dev/full", folder / "t.segments.csv.partial");
  try {
    write_sidecars(folder.string(), "t", 120, {{0, 9}}, nlohmann::json::object());
    ADD_FAILURE() << "no error for a sidecar on a full disk";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(csv.string()), std::string::npos) << e.what();
  }
  EXPECT_TRUE(std::filesystem::exists(folder / "t.segments.json"));
  std::ifstream previous(csv);
  std::string line;
  std::getline(previous, line);
  EXPECT_EQ(line, "the previous take's segments");
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(
      folder / "t.segments.csv.partial")));  // no half-written file left behind
  std::filesystem::remove_all(folder);
}

// A take's files are named by take_file_name, whatever name the take was given (a flag, a
// trigger): none reaches outside its folder.
TEST(Sidecars, ATakesFilesStayInTheirFolderWhateverItsName) {
  const auto root = std::filesystem::temp_directory_path() / "mocapseg_sidecars_names";
  std::filesystem::remove_all(root);
  const auto folder = root / "out";
  write_sidecars(folder.string(), "../escaped", 120, {{0, 9}}, nlohmann::json::object());
  EXPECT_TRUE(std::filesystem::exists(folder / ".._escaped.segments.json"));
  EXPECT_TRUE(std::filesystem::exists(folder / ".._escaped.segments.csv"));
  EXPECT_FALSE(std::filesystem::exists(root / "escaped.segments.json"));
  const ClipFormat text{"txt", [](std::ostream& out, const Eigen::Ref<const ChannelRows>& rows) {
                          out << rows.rows() << '\n';
                        }};
  EXPECT_EQ(clip_path(folder.string(), "../escaped", text, 0),
            (folder / ".._escaped.segment-0.txt").string());
  std::filesystem::remove_all(root);
}

/// The clip files in `folder`, by name (anything else there, a .partial left behind, counts).
std::vector<std::string> files_in(const std::filesystem::path& folder) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(folder))
    names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(LiveClips, WritesEachClosedSegmentOnceAndRewritesOnlyTheOnesThatMoved) {
  const Skeleton skeleton = root_only_skeleton();
  const ChannelRows take = numbered_take(30);
  const auto folder = std::filesystem::temp_directory_path() / "mocapseg_live_clips_unit";
  std::filesystem::remove_all(folder);
  LiveClips clips(folder.string(), "t", amc_clips(skeleton));
  // Frames 0-19 captured, one boundary refined at 8: segment 0 is closed.
  clips.update(take.topRows(20), {{0, 7}});
  clips.flush();
  EXPECT_EQ(files_in(folder), std::vector<std::string>{"t.segment-0.amc"});
  // A second boundary at 15: segment 0 is unchanged, segment 1 is new.
  clips.update(take.topRows(25), {{0, 7}, {8, 14}});
  clips.flush();
  EXPECT_EQ(clips.files_written(), 2u);
  // A revision moves the second boundary to 17: only segment 1 is written again.
  clips.update(take.topRows(25), {{0, 7}, {8, 16}});
  clips.flush();
  EXPECT_EQ(clips.files_written(), 3u);
  EXPECT_TRUE(read_amc((folder / "t.segment-1.amc").string(), skeleton).channels ==
              take.middleRows(8, 9));
  // The take ends: the first boundary was retracted, and the whole take is two segments.
  clips.update(take, {{0, 16}, {17, 29}});
  clips.flush();
  EXPECT_EQ(files_in(folder), (std::vector<std::string>{"t.segment-0.amc", "t.segment-1.amc"}));
  EXPECT_TRUE(read_amc((folder / "t.segment-0.amc").string(), skeleton).channels ==
              take.topRows(17));
  EXPECT_TRUE(read_amc((folder / "t.segment-1.amc").string(), skeleton).channels ==
              take.middleRows(17, 13));
  std::filesystem::remove_all(folder);
}

TEST(LiveClips, ARetractionThatMergesTheLastClosedSegmentRemovesItsClip) {
  const Skeleton skeleton = root_only_skeleton();
  const ChannelRows take = numbered_take(30);
  const auto folder = std::filesystem::temp_directory_path() / "mocapseg_live_clips_removal";
  std::filesystem::remove_all(folder);
  LiveClips clips(folder.string(), "t", amc_clips(skeleton));
  clips.update(take.topRows(25), {{0, 7}, {8, 14}});
  clips.update(take.topRows(26), {{0, 7}});  // the boundary at 15 retracted: 8-25 is open again
  clips.flush();
  EXPECT_EQ(files_in(folder), std::vector<std::string>{"t.segment-0.amc"});
  std::filesystem::remove_all(folder);
}

TEST(LiveClips, AnUnwritableFolderIsReportedNamingTheClipAndTheNextFlushIsClean) {
  const Skeleton skeleton = root_only_skeleton();
  const ChannelRows take = numbered_take(10);
  const auto folder = std::filesystem::temp_directory_path() / "mocapseg_live_clips_blocked";
  std::filesystem::remove_all(folder);
  std::ofstream(folder.string()) << "not a folder";
  LiveClips clips(folder.string(), "t", amc_clips(skeleton));
  clips.update(take, {{0, 4}});
  try {
    clips.flush();
    FAIL() << "flush() should report the failed write";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("mocapseg_live_clips_blocked/t.segment-0.amc"),
              std::string::npos)
        << e.what();
  }
  EXPECT_NO_THROW(clips.flush());  // reported once
  EXPECT_THROW(clips.update(take, {{0, 10}}), std::invalid_argument);  // past the frames held
  std::filesystem::remove_all(folder);
}

}  // namespace
}  // namespace mocapseg::sinks
