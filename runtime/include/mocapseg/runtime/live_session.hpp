// One live take: frames handed over by any driver go through a lock-free SPSC ring to the
// segmenter's own thread, whose events are published to an EventFanout. A full ring follows
// SessionOptions::overflow: drop the oldest frame (a live source: the driver never waits), drop
// the newest, or block the driver (a file replayed losslessly); a dropped frame is counted, and
// reported in the event stream.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "mocapseg/sinks/fanout.hpp"
#include "mocapseg/sinks/frame_observer.hpp"
#include "mocapseg/sinks/live_clips.hpp"
#include "mocapseg/spsc_ring.hpp"
#include "mocapseg/streaming.hpp"

namespace mocapseg::runtime {

/// A frame as it crosses threads: a copy of its channels (the driver's buffer is not ours).
struct FrameSlot {
  static constexpr int kMaxChannels = 128;  ///< CMU skeletons have 62
  int number = 0;
  double handed_over = 0;  ///< steady clock, seconds (the driver's Frame::timestamp)
  std::array<double, kMaxChannels> values{};
};

struct SessionOptions {
  StreamParams stream;
  std::size_t ring_capacity = 1024;  ///< frames (8.5 s at 120 fps); a power of two
  OverflowPolicy overflow = OverflowPolicy::drop_oldest;
  std::string take;                  ///< name carried by every event line
  /// A live view's feed (may be null): told of the take, then sampled on the segmenter thread
  /// every `observe_every` frames and after the last one.
  std::shared_ptr<sinks::FrameObserver> observer = nullptr;
  int observe_every = 2;  ///< 60 samples a second at 120 fps: a smooth curve, a small cost
  /// The source's capture rate: `stream`'s frame counts (120-fps frames) are scaled to it.
  double fps = kCmuFps;
  /// Keep every segmented frame's channels (recorded_frames()); `clips` implies it.
  bool record = false;
  /// Keep every frame's and event's latency (frame_latencies(), event_latencies()): what the
  /// latency command measures. Off, a session of any length keeps only the newest frame's.
  bool keep_latencies = false;
  /// The take's clips, kept current as it goes (may be null; cut from the recording): told, on the
  /// segmenter thread, the segments the stream has closed whenever a refined or retracted event
  /// changes them, and at the end the whole take's segmentation.
  std::shared_ptr<sinks::LiveClips> clips = nullptr;
  /// Called on the segmenter thread with the whole take's segmentation once its final clips
  /// are on disk, before its end event goes out: the take's other files are written here, so
  /// that a consumer acting on the end event finds them. Should not throw (an exception is
  /// published as an error event, and the end event still follows).
  std::function<void(const std::vector<Interval>&)> before_end = nullptr;
};

struct SessionStats {
  std::uint64_t frames_processed = 0;
  std::uint64_t frames_dropped = 0;
  std::uint64_t events_published = 0;
  std::uint64_t frames_repaired = 0;  ///< frames with non-finite values (StreamingSegmenter::push)
  /// Refinements the history clipped (StreamingSegmenter::refinements_clipped).
  std::uint64_t refinements_clipped = 0;
  double first_handover = 0;   ///< steady seconds of the first frame's handover
  double last_handover = 0;    ///< ... of the last one
  double last_processed = 0;   ///< when the last frame left the segmenter
};

class LiveSession {
 public:
  /// Starts the segmenter thread ("mocapseg-seg"). `fanout` must outlive the session.
  LiveSession(const Skeleton& skeleton, SessionOptions options, sinks::EventFanout& fanout);
  ~LiveSession();  ///< finish()
  LiveSession(const LiveSession&) = delete;
  LiveSession& operator=(const LiveSession&) = delete;

  /// Driver thread: copies the frame into the ring. Never blocks with drop_oldest.
  void on_frame(const Frame& frame) noexcept;
  /// The take has ended: drains the ring, flushes the segmenter (its last events and `end`),
  /// joins the thread. Idempotent.
  void finish();

  /// After finish(), with SessionOptions::keep_latencies: per-frame latency (handover to
  /// processed), seconds, in processing order.
  [[nodiscard]] const std::vector<double>& frame_latencies() const { return frame_latencies_; }
  /// After finish(), with SessionOptions::keep_latencies: latency of each event (capture of the
  /// causing frame to publication), seconds.
  [[nodiscard]] const std::vector<double>& event_latencies() const { return event_latencies_; }
  /// After finish(): the whole take's segmentation.
  [[nodiscard]] std::vector<Interval> segments() const { return segmenter_.segments(); }
  [[nodiscard]] int frames() const { return segmenter_.frames(); }
  /// After finish(), with SessionOptions::record: the channels of every frame segmented, in
  /// order (the frames segments() counts; dropped ones are not in it, non-finite values held).
  /// A view of the session's recording, valid while the session lives.
  [[nodiscard]] Eigen::Map<const ChannelRows> recorded_frames() const;
  [[nodiscard]] SessionStats stats() const;

 private:
  void run() noexcept;
  void process(const FrameSlot& slot);
  void publish(const std::vector<BoundaryEvent>& events);
  void publish_dropped();
  /// SessionOptions::clips: the segments closed so far (all, at the end of the take).
  void update_clips(bool at_end);
  /// The take has ended: its final clips, then SessionOptions::before_end.
  void write_take_files();
  void publish_error(const std::string& what);
  void observe(double latency) noexcept;

  SessionOptions options_;
  int channels_;
  StreamingSegmenter segmenter_;
  sinks::EventFanout& fanout_;
  SpscRing<FrameSlot> ring_;
  std::atomic<bool> producer_done_{false};
  std::atomic<std::uint64_t> wake_{0};  // bumped per frame and at finish; the consumer waits on it
  std::thread thread_;
  std::vector<double> frame_latencies_;  // SessionOptions::keep_latencies
  double last_latency_ = -1;              // the newest frame's, for the observer; -1: none yet
  std::vector<double> recorded_;  // SessionOptions::record: frames x channels, row by row
  std::vector<double> event_latencies_;
  std::uint64_t dropped_reported_ = 0;
  sinks::FrameTelemetry telemetry_;  // reused: sampling a frame allocates nothing
  // Written by the segmenter thread, read by stats() on any: atomic, as the counters are.
  std::atomic<double> first_handover_{0}, last_handover_{0}, last_processed_{0};
  std::atomic<std::uint64_t> processed_{0};
  std::atomic<std::uint64_t> repaired_{0};
  std::atomic<std::uint64_t> clipped_{0};
  std::atomic<std::uint64_t> published_{0};
};

}  // namespace mocapseg::runtime
