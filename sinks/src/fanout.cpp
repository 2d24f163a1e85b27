#include "mocapseg/sinks/fanout.hpp"

#include <pthread.h>

#include <cstdio>
#include <utility>

namespace mocapseg::sinks {

EventFanout::EventFanout(FanoutOptions options) : options_(options), next_seq_(options.first_seq) {}

EventFanout::~EventFanout() { stop(); }

void EventFanout::add_sink(std::shared_ptr<EventSink> sink) {
  auto worker = std::make_unique<Worker>();
  worker->sink = std::move(sink);
  Worker& w = *worker;
  std::lock_guard lock(mutex_);
  if (stopped_) return;
  w.thread = std::thread([&w] { run(w); });
  workers_.push_back(std::move(worker));
}

std::uint64_t EventFanout::publish(OutgoingEvent event) noexcept {
  try {
    std::lock_guard lock(mutex_);
    if (stopped_) return 0;
    if (event.seq == 0) {
      event.seq = next_seq_;
      event.line = stamp_seq(std::move(event.line), event.seq);
    }
    if (event.seq >= next_seq_) next_seq_ = event.seq + 1;
    const std::uint64_t seq = event.seq;
    const EventPtr shared = std::make_shared<const OutgoingEvent>(std::move(event));
    for (const auto& worker : workers_) {
      bool queued = false;
      {
        std::lock_guard worker_lock(worker->mutex);
        if (worker->queue.size() < options_.max_backlog) {
          worker->queue.push_back(shared);
          queued = true;
        }
      }
      if (queued) {
        worker->wake.notify_one();
      } else {
        // Once per 1024 drops: stderr must not become the slow consumer itself.
        if (dropped_.fetch_add(1) % 1024 == 0)
          std::fprintf(stderr, "mocapseg: event sink backlog full, dropping events (seq %llu)\n",
                       static_cast<unsigned long long>(seq));
      }
    }
    return seq;
  } catch (...) {  // bad_alloc: losing one event beats terminating the segmenter
    dropped_.fetch_add(1);
    return 0;
  }
}

std::uint64_t EventFanout::publish(const BoundaryEvent& event, const std::string& take,
                                   double emitted_wall_s) noexcept {
  try {
    return publish(OutgoingEvent{0, event_line(event, take, emitted_wall_s)});
  } catch (...) {
    dropped_.fetch_add(1);
    return 0;
  }
}

void EventFanout::run(Worker& worker) {
  pthread_setname_np(pthread_self(), "mocapseg-sink");
  std::deque<EventPtr> batch;
  for (;;) {
    {
      std::unique_lock lock(worker.mutex);
      worker.wake.wait(lock, [&] { return worker.stopping || !worker.queue.empty(); });
      if (worker.queue.empty()) return;  // stopping, and everything delivered
      batch.swap(worker.queue);          // O(1): the publisher waits for a swap, never for I/O
    }
    for (const EventPtr& event : batch) worker.sink->deliver(event);
    worker.sink->flush();
    batch.clear();
  }
}

void EventFanout::stop() noexcept {
  std::vector<std::unique_ptr<Worker>> workers;
  {
    std::lock_guard lock(mutex_);
    stopped_ = true;
    workers.swap(workers_);
  }
  for (auto& worker : workers) {
    {
      std::lock_guard lock(worker->mutex);
      worker->stopping = true;
    }
    worker->wake.notify_one();
    if (worker->thread.joinable()) worker->thread.join();
  }
}

std::uint64_t EventFanout::last_seq() const {
  std::lock_guard lock(mutex_);
  return next_seq_ - 1;
}

std::uint64_t EventFanout::dropped() const { return dropped_.load(); }

void JsonLinesSink::deliver(const EventPtr& event) noexcept {
  try {
    out_ << event->line << '\n';
  } catch (
      ...) {  // a stream with exceptions enabled: a closed stdout must not kill the sink thread
  }
}

void JsonLinesSink::flush() noexcept {
  try {
    out_.flush();
  } catch (...) {
  }
}

}  // namespace mocapseg::sinks
