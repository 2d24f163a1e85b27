// The one thread of a FrameSource that runs on its own (the replay driver, the USB source):
// started by each start(), joined by stop() and wait(), never joined from itself, since a frame
// callback may stop its own source.
#pragma once

#if defined(__linux__)
#include <pthread.h>
#endif

#include <atomic>
#include <stdexcept>
#include <thread>
#include <utility>

namespace mocapseg {

class SourceThread {
 public:
  SourceThread() = default;
  SourceThread(const SourceThread&) = delete;
  SourceThread& operator=(const SourceThread&) = delete;
  ~SourceThread() { join(); }

  /// Joins a thread that ended by itself, calls `reset` (the source's counters, its last error),
  /// then runs `body` on a new thread named `name` (shown by top and gdb; at most 15 characters).
  /// running() holds from here until `body` returns, so `body` writes its final state first.
  /// Throws std::logic_error(`already_running`) while a previous body runs, and what
  /// std::thread throws (then nothing runs).
  template <class Reset, class Body>
  void start(const char* name, const char* already_running, Reset&& reset, Body body) {
    if (running()) throw std::logic_error(already_running);
    if (thread_.joinable()) thread_.join();
    reset();
    running_.store(true, std::memory_order_release);
    try {
      thread_ = std::thread([this, name, body = std::move(body)]() mutable {
#if defined(__linux__)
        pthread_setname_np(pthread_self(), name);
#endif
        // Set here, not compared with thread_: start() may still be assigning thread_ while a
        // first callback already calls stop().
        current_ = this;
        body();
        running_.store(false, std::memory_order_release);
      });
    } catch (...) {
      running_.store(false, std::memory_order_release);
      throw;
    }
  }

  [[nodiscard]] bool running() const noexcept { return running_.load(std::memory_order_acquire); }
  /// Whether the caller is this thread (a frame callback).
  [[nodiscard]] bool is_current() const noexcept { return current_ == this; }
  /// Waits for the thread to end; from the thread itself it returns at once.
  void join() {
    if (!is_current() && thread_.joinable()) thread_.join();
  }

 private:
  static inline thread_local const SourceThread* current_ = nullptr;
  std::thread thread_;
  std::atomic<bool> running_{false};
};

}  // namespace mocapseg
