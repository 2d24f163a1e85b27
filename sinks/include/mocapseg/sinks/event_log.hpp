// EventLogSink: an append-only file of event lines, and the source of `since <seq>` replays.
// Each line goes out in one write(2) of line + '\n' on an O_APPEND fd, so a crash tears at most the
// line being written; readers skip a torn last line, and reopening the log cuts it off, so every
// line on disk parses again before new ones are appended after it.
// One writer per file (one process, one sink): the repair and the cut-back on a failed write
// assume nobody else appends.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "mocapseg/sinks/fanout.hpp"

namespace mocapseg::sinks {

struct EventLogOptions {
  /// fsync after every line: survives power loss, not only a process crash, at one disk flush per
  /// event (events are rare, so affordable; off by default for tests and laptops).
  bool fsync = false;
};

class EventLogSink : public EventSink {
 public:
  /// Opens (creates) `path` for appending, and its missing folders, as `--out` does; throws
  /// std::system_error (or std::filesystem::filesystem_error) naming it if it cannot.
  explicit EventLogSink(std::string path, EventLogOptions options = {});
  ~EventLogSink() override;
  EventLogSink(const EventLogSink&) = delete;
  EventLogSink& operator=(const EventLogSink&) = delete;

  void deliver(const EventPtr& event) noexcept override;

  /// Every complete, parseable line with seq > `seq`, in file order. Reads through its own fd, so
  /// it may run on any thread while deliver() appends; a line being appended is not yet complete.
  [[nodiscard]] std::vector<OutgoingEvent> read_since(std::uint64_t seq) const;
  /// The same, for any log file (no sink needed); a missing file is an empty log.
  [[nodiscard]] static std::vector<OutgoingEvent> read_file(const std::string& path,
                                                            std::uint64_t seq);

  /// Highest seq on disk (0 for an empty log): a restarted process continues from last_seq() + 1.
  [[nodiscard]] std::uint64_t last_seq() const { return last_seq_.load(); }

 private:
  const std::string path_;
  const EventLogOptions options_;
  int fd_ = -1;
  long long size_ = 0;  // bytes of complete lines: a failed write is cut back to here
  std::string buffer_;  // line + '\n', reused: no allocation per event once warm
  std::atomic<std::uint64_t> last_seq_{0};
  std::atomic<std::uint64_t> write_errors_{0};  // the first one is reported on stderr
};

}  // namespace mocapseg::sinks
