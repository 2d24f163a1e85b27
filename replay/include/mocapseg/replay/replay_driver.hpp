// Replays a recorded take as a live source: a thread of its own hands the take's frames to a
// callback at the capture rate (or 0.25 to 16 times it, or as fast as possible), each stamped on
// the steady clock when handed over, so the streaming chain runs and its latency is measured as
// if a capture system were feeding it.
//
// Pacing uses absolute deadlines: frame k of a run is due at start + k * period / speed, so a
// late frame (a slow callback, a late wake-up) does not push back the frames after it and the
// replay does not drift. The handover time minus the deadline of every frame is kept for the
// latency report.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "mocapseg/acclaim.hpp"
#include "mocapseg/bvh.hpp"
#include "mocapseg/frame_source.hpp"
#include "mocapseg/source_thread.hpp"
#include "mocapseg/streaming.hpp"

namespace mocapseg::replay {

/// A recorded take's files: an ASF skeleton with its AMC motion, or one BVH file (skeleton and
/// motion in one).
struct TakeFiles {
  std::string asf;
  std::string amc;
  std::string bvh;
  int frames = 0;  ///< read only the first N frames; 0 = all
  double fps = 0;  ///< the take's capture rate; 0 = its file's (a BVH's Frame Time; AMC: 120)
};

/// A take read from its files: what replay plays and the offline commands segment.
struct RecordedTake {
  Skeleton skeleton;
  Motion motion;
  double fps = kCmuFps;  ///< TakeFiles::fps, else a BVH's Frame Time, else CMU's 120
  BvhLayout bvh_layout;  ///< a BVH take's hierarchy, Frame Time 1 / fps (empty for ASF/AMC)
};

/// Reads a take with the reader its files call for, whatever their names: BVH when `bvh` is
/// given, else ASF and AMC. Throws std::invalid_argument when `files` are neither a BVH alone nor
/// an ASF with its AMC, and the readers' errors (naming the file).
[[nodiscard]] RecordedTake read_take(const TakeFiles& files);

/// The paced speeds a replay takes, times real time (0 besides: unpaced).
inline constexpr double kMinSpeed = 0.25;
inline constexpr double kMaxSpeed = 16;
/// That range as messages and help texts say it: "0.25 .. 16".
[[nodiscard]] std::string speed_range();

struct ReplayOptions {
  double speed = 1.0;  ///< times real time, kMinSpeed .. kMaxSpeed; 0 = as fast as possible, unpaced
  bool loop = false;   ///< after `to`, start again at `from`, until stop()
  int from = 0;        ///< first frame, 0-based
  int to = -1;         ///< last frame, inclusive; -1 = the take's last frame
  double fps = 0;      ///< the take's frame rate (RecordedTake::fps); 0 = 120 (CMU's)
};

/// A FrameSource whose status() counts frames over all passes of a loop; connected while running,
/// dropped always 0 (a file loses nothing); last_error is what() of the exception that ended it.
class ReplayDriver final : public FrameSource {
 public:
  /// Throws std::invalid_argument for options out of range (an empty range, speed outside
  /// 0.25 .. 16 and not 0, fps not positive) or a motion whose rows do not match the skeleton.
  /// `bvh_layout`: the BVH file the take came from (empty for ASF/AMC), to write its frames back.
  ReplayDriver(Skeleton skeleton, Motion motion, ReplayOptions options = {},
               BvhLayout bvh_layout = {});
  /// Plays `take` at its rate: options.fps is take.fps.
  ReplayDriver(RecordedTake take, ReplayOptions options);
  ~ReplayDriver() override;  ///< stop()s a running replay

  ReplayDriver(const ReplayDriver&) = delete;
  ReplayDriver& operator=(const ReplayDriver&) = delete;

  /// Starts the replay thread ("mocapseg-replay"), which calls `callback` once per frame. A
  /// Frame's channels point into motion() and stay valid while the driver lives. An exception
  /// from the callback ends the replay and is reported by status(). Throws std::logic_error
  /// when a replay is already running.
  void start(Callback callback) override;
  /// Asks the thread to stop (waking it from a pacing wait) and joins it. Called from the
  /// callback it only asks: the thread ends after the callback returns.
  void stop() override;
  /// Joins the thread once the replay has ended by itself (the range played, or an exception);
  /// in loop mode that is only after a stop() from another thread. No-op from the callback.
  void wait() override;

  [[nodiscard]] SourceStatus status() const override;
  /// Handover time minus deadline, seconds: one entry per frame of the range played so far
  /// (entry i is frame from + i; a later pass of a loop overwrites). Empty when unpaced
  /// (speed 0). Throws std::logic_error while the replay runs: the thread is writing it.
  [[nodiscard]] std::span<const double> pacing_errors() const;

  [[nodiscard]] const Skeleton& skeleton() const override { return skeleton_; }
  [[nodiscard]] const Motion& motion() const { return motion_; }
  [[nodiscard]] const ReplayOptions& options() const { return options_; }
  /// A BVH take's hierarchy, value order and Frame Time (1 / options().fps when that was given);
  /// empty for ASF/AMC.
  [[nodiscard]] const BvhLayout& bvh_layout() const { return bvh_layout_; }

 private:
  void run(const Callback& callback) noexcept;
  void play(const Callback& callback);
  void request_stop();

  Skeleton skeleton_;
  Motion motion_;
  ReplayOptions options_;
  BvhLayout bvh_layout_;
  std::vector<double> pacing_errors_;  // one per frame of the range, allocated once
  std::size_t recorded_ = 0;           // entries of pacing_errors_ written

  std::atomic<std::int64_t> frames_sent_{0};
  std::atomic<bool> stop_requested_{false};
  mutable std::mutex mutex_;      // guards last_error_; pairs with wake_ for stop requests
  std::condition_variable wake_;  // ends a pacing wait early when stop() is called
  std::string last_error_;
  SourceThread thread_;  // last: it goes first, joined, before what its thread uses
};

}  // namespace mocapseg::replay
