#include "mocapseg/sinks/event_log.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string_view>
#include <system_error>

#include <nlohmann/json.hpp>

namespace mocapseg::sinks {
namespace {

[[noreturn]] void throw_errno(const std::string& what) {
  throw std::system_error(errno, std::generic_category(), what);
}

/// The whole file; empty if it does not exist.
std::string slurp(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) return {};
    throw_errno("cannot open event log " + path);
  }
  std::string data;
  char chunk[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int saved = errno;
      ::close(fd);
      errno = saved;
      throw_errno("cannot read event log " + path);
    }
    if (n == 0) break;
    data.append(chunk, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return data;
}

/// seq of one line, 0 if it does not parse or has none.
std::uint64_t line_seq(std::string_view line) {
  const auto j = nlohmann::json::parse(line, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return 0;
  const auto it = j.find("seq");
  if (it == j.end() || !it->is_number_unsigned()) return 0;
  return it->get<std::uint64_t>();
}

/// Calls f(line, seq) for each complete line (ending in '\n') that parses with a seq; returns the
/// byte length of the complete lines, so the caller can tell a torn tail from the rest.
template <class F>
std::size_t for_each_line(const std::string& data, F&& f) {
  std::size_t start = 0;
  for (;;) {
    const std::size_t newline = data.find('\n', start);
    if (newline == std::string::npos) return start;  // the rest, if any, is torn
    const std::string_view line(data.data() + start, newline - start);
    if (const std::uint64_t seq = line_seq(line); seq != 0) f(line, seq);
    start = newline + 1;
  }
}

/// Throws std::runtime_error unless `path` is missing or a regular file: a device or a FIFO
/// would be read for ever (/dev/zero) or block, and no log can be appended to it.
void require_regular_file(const std::string& path) {
  std::error_code error;
  const auto status = std::filesystem::status(path, error);
  if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
    throw std::runtime_error("event log " + path + " is not a regular file");
}

/// Throws std::runtime_error unless `data`, a file's bytes, is empty or an event log: its first
/// line, complete or torn, one that this sink wrote. Anything else is some other file, which
/// appending (and cutting its last line as torn) would damage.
void require_event_log(const std::string& path, const std::string& data) {
  if (data.empty()) return;
  const std::size_t newline = data.find('\n');
  const bool ours = newline == std::string::npos
                        ? data.starts_with("{\"seq\":")
                        : line_seq(std::string_view(data).substr(0, newline)) != 0;
  if (!ours)
    throw std::runtime_error(path +
                             ":1: not a line of a mocapseg event log; --events appends to "
                             "its own logs only (give a new file)");
}

}  // namespace

EventLogSink::EventLogSink(std::string path, EventLogOptions options)
    : path_(std::move(path)), options_(options) {
  require_regular_file(path_);
  if (const auto folder = std::filesystem::path(path_).parent_path(); !folder.empty())
    std::filesystem::create_directories(folder);
  const std::string data = slurp(path_);
  require_event_log(path_, data);
  std::uint64_t last = 0;
  const std::size_t complete =
      for_each_line(data, [&](std::string_view, std::uint64_t seq) { last = std::max(last, seq); });
  if (last == std::numeric_limits<std::uint64_t>::max())
    throw std::runtime_error(path_ +
                             ": the log's last seq is the largest there is; give a new file");
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) throw_errno("cannot open event log " + path_);
  if (complete < data.size()) {
    // A torn last line from a crash: appending after it would glue the next event onto it and lose
    // that one too, so cut it off (it was lost either way).
    if (::ftruncate(fd_, static_cast<off_t>(complete)) != 0) {
      const int saved = errno;
      ::close(fd_);
      errno = saved;
      throw_errno("cannot truncate torn line of event log " + path_);
    }
    std::fprintf(stderr, "mocapseg: %s: dropped a torn last line (%zu bytes)\n", path_.c_str(),
                 data.size() - complete);
  }
  size_ = static_cast<long long>(complete);
  last_seq_ = last;
  buffer_.reserve(512);
}

EventLogSink::~EventLogSink() {
  if (fd_ >= 0) ::close(fd_);
}

void EventLogSink::deliver(const EventPtr& event) noexcept {
  try {
    buffer_.assign(event->line);
    buffer_.push_back('\n');
  } catch (...) {
    write_errors_.fetch_add(1);
    return;
  }
  std::size_t done = 0;
  while (done < buffer_.size()) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    // A short write (disk nearly full) continues; a regular file almost never does it.
    done += static_cast<std::size_t>(n);
  }
  if (done < buffer_.size()) {
    // Half a line on disk would corrupt the line after it: cut back to the last complete line.
    const bool cut = done == 0 || ::ftruncate(fd_, static_cast<off_t>(size_)) == 0;
    if (write_errors_.fetch_add(1) == 0 || !cut)
      std::fprintf(stderr, "mocapseg: %s: cannot append event (seq %llu)%s\n", path_.c_str(),
                   static_cast<unsigned long long>(event->seq),
                   cut ? "" : "; a torn line is left, readers skip it");
    return;
  }
  size_ += static_cast<long long>(done);
  if (options_.fsync && ::fsync(fd_) != 0) write_errors_.fetch_add(1);
  if (event->seq > last_seq_.load()) last_seq_ = event->seq;
}

std::vector<OutgoingEvent> EventLogSink::read_since(std::uint64_t seq) const {
  return read_file(path_, seq);
}

std::vector<OutgoingEvent> EventLogSink::read_file(const std::string& path, std::uint64_t seq) {
  const std::string data = slurp(path);
  std::vector<OutgoingEvent> events;
  for_each_line(data, [&](std::string_view line, std::uint64_t line_seq_value) {
    if (line_seq_value > seq) events.push_back({line_seq_value, std::string(line)});
  });
  return events;
}

}  // namespace mocapseg::sinks
