// EventFanout: the segmenter's thread publishes, sinks consume on their own threads. publish() is a
// seq stamp and one enqueue per sink (O(1) in the number of consumers, no I/O), so a slow stdout
// pipe, a full disk or a stuck TCP client never delays the next frame.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include "mocapseg/sinks/event_line.hpp"

namespace mocapseg::sinks {

/// A consumer of event lines. deliver() and flush() run on the sink's own fan-out thread, one event
/// at a time in seq order, so a sink needs no locking of its own for them.
class EventSink {
 public:
  virtual ~EventSink() = default;
  virtual void deliver(const EventPtr& event) noexcept = 0;
  /// After each batch the fan-out handed over: a sink that buffers pushes it out here.
  virtual void flush() noexcept {}
};

struct FanoutOptions {
  /// Events queued per sink before new ones are dropped for it (counted in dropped()). A bound, not
  /// a throttle: the publisher must never wait, and memory must not grow without limit.
  std::size_t max_backlog = 1 << 16;
  /// seq of the first event; a process appending to an existing log passes log.last_seq() + 1.
  std::uint64_t first_seq = 1;
};

class EventFanout {
 public:
  explicit EventFanout(FanoutOptions options = {});
  ~EventFanout();  ///< stop()
  EventFanout(const EventFanout&) = delete;
  EventFanout& operator=(const EventFanout&) = delete;

  /// Starts a delivery thread ("mocapseg-sink") for `sink`; it receives events published from now.
  void add_sink(std::shared_ptr<EventSink> sink);

  /// Stamps the next seq onto a line without one (event.seq == 0); a nonzero seq is kept and must
  /// exceed every earlier one. Returns the event's seq, 0 after stop().
  std::uint64_t publish(OutgoingEvent event) noexcept;
  /// Builds the line (event_line) and publishes it.
  std::uint64_t publish(const BoundaryEvent& event, const std::string& take,
                        double emitted_wall_s) noexcept;

  /// Delivers everything already published to every sink, then joins the threads. Idempotent.
  void stop() noexcept;

  [[nodiscard]] std::uint64_t last_seq() const;
  /// Events dropped over all sinks because a backlog was full (or memory ran out).
  [[nodiscard]] std::uint64_t dropped() const;

 private:
  struct Worker {
    std::shared_ptr<EventSink> sink;
    std::mutex mutex;
    std::condition_variable wake;
    std::deque<EventPtr> queue;
    bool stopping = false;
    std::thread thread;
  };
  static void run(Worker& worker);

  const FanoutOptions options_;
  mutable std::mutex mutex_;  // seq order == enqueue order; guards workers_ and next_seq_
  std::vector<std::unique_ptr<Worker>> workers_;
  std::uint64_t next_seq_;
  bool stopped_ = false;
  std::atomic<std::uint64_t> dropped_{0};
};

/// JSON Lines on an std::ostream (stdout): one line per event, flushed after each batch so a pipe
/// reader sees an event as soon as it exists.
class JsonLinesSink : public EventSink {
 public:
  explicit JsonLinesSink(std::ostream& out) : out_(out) {}
  void deliver(const EventPtr& event) noexcept override;
  void flush() noexcept override;

 private:
  std::ostream& out_;
};

}  // namespace mocapseg::sinks
