// A take's clips kept up to date while it is captured (`--clips` with replay and live): the
// operator gets each behaviour as its own file while the actor performs, not only at take end.
// A segment's clip is written once the stream has refined both its boundaries, rewritten when a
// revision moves one of them, and removed when a retraction merges it away; at take end the
// final segmentation's clips are the ones write_clips would write, under the same names.
// Files are written on a thread of their own, so a slow disk never holds up the segmenter.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "mocapseg/sinks/sidecar.hpp"

namespace mocapseg::sinks {

class LiveClips {
 public:
  /// Clips of `take` go to clip_path(folder, take, format, k); the folder is created at the
  /// first write.
  LiveClips(std::string folder, std::string take, ClipFormat format);
  ~LiveClips();  ///< finishes the writes queued, then joins the writer thread
  LiveClips(const LiveClips&) = delete;
  LiveClips& operator=(const LiveClips&) = delete;

  /// The producer's thread: the take's segments as far as the stream has closed them, cut from
  /// `rows` (the take's frames so far). The frames of each segment that is new or has moved
  /// since the last update are copied and queued for writing (a copy per clip written, none
  /// per frame); the clips past the last segment are queued for removal. Throws
  /// std::invalid_argument when a segment lies outside `rows`.
  void update(const Eigen::Ref<const ChannelRows>& rows, const std::vector<Interval>& segments);
  /// Waits until every queued write and removal is done (their failures stay for flush()).
  void wait_written();
  /// wait_written(); then, if some failed since the last flush, throws std::runtime_error
  /// naming the first one's file and how many more failed. (Each failure is also said on
  /// stderr when it happens.)
  void flush();
  /// Clips written so far, rewrites included.
  [[nodiscard]] std::uint64_t files_written() const;

 private:
  /// Segment `index`'s frames to write, or nothing: remove its clip.
  struct Job {
    std::size_t index = 0;
    std::optional<ChannelRows> frames;
  };
  void run();
  void perform(const Job& job);

  std::string folder_, take_;
  ClipFormat format_;
  std::vector<Interval> queued_;  // producer's thread: the segments as last queued, by index
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Job> jobs_;
  bool busy_ = false, stopping_ = false;
  std::uint64_t failures_ = 0;  // since the last flush
  std::string first_failure_;
  std::uint64_t files_written_ = 0;
  std::thread writer_;
};

}  // namespace mocapseg::sinks
