#include "mocapseg/runtime/live_session.hpp"

#include <pthread.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "mocapseg/frame_source.hpp"
#include "mocapseg/report.hpp"
#include "mocapseg/sinks/event_line.hpp"

namespace mocapseg::runtime {

namespace {

/// Live, the GMM fits of a refinement run beside the segmenter thread (same events: see
/// StreamParams::async_refinement), so frames never queue behind them; clips kept current are
/// cut from the recording.
SessionOptions as_run_live(SessionOptions options) {
  options.stream.async_refinement = true;
  if (options.clips) options.record = true;
  return options;
}

}  // namespace

LiveSession::LiveSession(const Skeleton& skeleton, SessionOptions options,
                         sinks::EventFanout& fanout)
    : options_(as_run_live(std::move(options))),
      channels_(skeleton.channels),
      segmenter_(skeleton, at_frame_rate(options_.stream, options_.fps)),
      fanout_(fanout),
      ring_(options_.ring_capacity, options_.overflow) {
  if (skeleton.channels > FrameSlot::kMaxChannels)
    throw std::invalid_argument("skeleton has " + std::to_string(skeleton.channels) +
                                " channels; a live frame holds at most " +
                                std::to_string(FrameSlot::kMaxChannels));
  if (options_.keep_latencies)
    frame_latencies_.reserve(1 << 20);  // 2.4 h at 120 fps before the vector ever grows
  // A minute of frames before the recording grows (doubling: rare, never per frame).
  if (options_.record)
    recorded_.reserve(static_cast<std::size_t>(60 * options_.fps) *
                      static_cast<std::size_t>(channels_));
  if (options_.observer) {
    std::vector<int> parents;
    for (const Bone& bone : skeleton.bones) parents.push_back(bone.parent);
    telemetry_.take = options_.observer->begin_take(
        {options_.take, std::move(parents), to_json(options_.stream),
         segmenter_.curve_description()});
  }
  thread_ = std::thread([this] { run(); });
  pthread_setname_np(thread_.native_handle(), "mocapseg-seg");
}

LiveSession::~LiveSession() { finish(); }

void LiveSession::on_frame(const Frame& frame) noexcept {
  FrameSlot slot;
  slot.number = frame.number;
  slot.handed_over = frame.timestamp;
  std::copy_n(frame.channels, channels_, slot.values.begin());
  (void)ring_.push(std::move(slot));
  wake_.fetch_add(1, std::memory_order_release);
  wake_.notify_one();
}

void LiveSession::finish() {
  if (!thread_.joinable()) return;
  producer_done_.store(true, std::memory_order_release);
  wake_.fetch_add(1, std::memory_order_release);
  wake_.notify_one();
  thread_.join();
}

Eigen::Map<const ChannelRows> LiveSession::recorded_frames() const {
  const auto frames = static_cast<Eigen::Index>(recorded_.size()) / channels_;
  return Eigen::Map<const ChannelRows>(recorded_.data(), frames, channels_);
}

SessionStats LiveSession::stats() const {
  return {processed_.load(), ring_.dropped(), published_.load(), repaired_.load(),
          clipped_.load(), first_handover_.load(std::memory_order_relaxed),
          last_handover_.load(std::memory_order_relaxed),
          last_processed_.load(std::memory_order_relaxed)};
}

void LiveSession::run() noexcept {
  try {
    FrameSlot slot;
    for (;;) {
      // Read the wake counter before looking at the ring: a frame pushed after the look bumps
      // it, so the wait below returns at once instead of sleeping past that frame.
      const std::uint64_t seen = wake_.load(std::memory_order_acquire);
      if (ring_.try_pop(slot)) {
        process(slot);
        continue;
      }
      if (producer_done_.load(std::memory_order_acquire)) {
        if (ring_.try_pop(slot)) {  // a frame pushed just before the flag
          process(slot);
          continue;
        }
        break;
      }
      wake_.wait(seen, std::memory_order_acquire);  // a futex: no polling, no added latency
    }
    publish_dropped();
    const std::vector<BoundaryEvent>& last = segmenter_.finish();
    clipped_.store(static_cast<std::uint64_t>(segmenter_.refinements_clipped()));
    write_take_files();
    publish(last);
    // The finished take's last frame and CCF values (finish() flushed the smoothing).
    if (last_latency_ >= 0) observe(last_latency_);
  } catch (const std::exception& e) {
    publish_error(e.what());
  }
}

void LiveSession::process(const FrameSlot& slot) {
  const auto& events = segmenter_.push({slot.values.data(), slot.number, slot.handed_over});
  if (options_.record) {
    const std::vector<double>& segmented = segmenter_.segmented_channels();
    recorded_.insert(recorded_.end(), segmented.begin(), segmented.end());
  }
  const double processed_at = steady_seconds();
  last_processed_.store(processed_at, std::memory_order_relaxed);
  last_latency_ = processed_at - slot.handed_over;
  if (options_.keep_latencies) frame_latencies_.push_back(last_latency_);
  if (segmenter_.frames() % std::max(options_.observe_every, 1) == 0) observe(last_latency_);
  if (processed_.load(std::memory_order_relaxed) == 0)
    first_handover_.store(slot.handed_over, std::memory_order_relaxed);
  last_handover_.store(slot.handed_over, std::memory_order_relaxed);
  processed_.fetch_add(1, std::memory_order_relaxed);
  repaired_.store(static_cast<std::uint64_t>(segmenter_.repaired_frames()),
                  std::memory_order_relaxed);
  clipped_.store(static_cast<std::uint64_t>(segmenter_.refinements_clipped()),
                 std::memory_order_relaxed);
  if (!events.empty()) {
    publish(events);
    // Only refined boundaries cut segments(): a provisional event changes none.
    if (std::any_of(events.begin(), events.end(),
                    [](const BoundaryEvent& e) { return e.type != EventType::provisional; }))
      update_clips(false);
  }
  if (ring_.dropped() != dropped_reported_) publish_dropped();
}

void LiveSession::publish(const std::vector<BoundaryEvent>& events) {
  for (const BoundaryEvent& event : events) {
    if (event.type == EventType::end) {
      fanout_.publish(sinks::OutgoingEvent{
          0, sinks::end_line({options_.take, segmenter_.frames(), options_.fps,
                              segmenter_.segments(), ring_.dropped(), to_json(options_.stream)})});
    } else {
      // Consumers on other machines compare wall clocks: the causing frame's handover is sent
      // as wall-clock time too, moved back from now by its age on the steady clock.
      const double wall = sinks::wall_clock_seconds();
      BoundaryEvent outgoing = event;
      outgoing.captured_at = wall - (steady_seconds() - event.captured_at);
      fanout_.publish(outgoing, options_.take, wall);
    }
    if (options_.keep_latencies) event_latencies_.push_back(steady_seconds() - event.captured_at);
    published_.fetch_add(1, std::memory_order_relaxed);
  }
}

void LiveSession::write_take_files() {
  // A failed clip write is reported by the clips' flush(), after the take.
  update_clips(true);
  if (options_.clips) options_.clips->wait_written();
  if (!options_.before_end) return;
  try {
    options_.before_end(segmenter_.segments());
  } catch (const std::exception& e) {
    publish_error(e.what());  // the end event still follows
  }
}

void LiveSession::publish_error(const std::string& what) {
  fanout_.publish(sinks::OutgoingEvent{
      0, json_text(nlohmann::json{{"type", "error"}, {"take", options_.take}, {"what", what}})});
}

void LiveSession::update_clips(bool at_end) {
  if (!options_.clips) return;
  std::vector<Interval> segments = segmenter_.segments();
  if (!at_end && !segments.empty()) segments.pop_back();  // still open: the take goes on in it
  try {
    options_.clips->update(recorded_frames(), segments);
  } catch (const std::exception& e) {
    publish_error(e.what());  // the take's segmentation goes on without those clips
  }
}

void LiveSession::observe(double latency) noexcept {
  if (!options_.observer) return;
  telemetry_.frame = segmenter_.frames() - 1;
  telemetry_.latency = latency;
  telemetry_.dropped = ring_.dropped();
  const CurvePoint curves = segmenter_.latest_curves();
  telemetry_.curve_frame = curves.frame;
  telemetry_.curve_first = curves.first;
  telemetry_.curve_second = curves.second;
  const JointPositions& pose = segmenter_.positions();
  telemetry_.joints = std::min(static_cast<int>(pose.cols()), sinks::FrameTelemetry::kMaxJoints);
  for (int j = 0; j < telemetry_.joints; ++j)
    for (int k = 0; k < 3; ++k)
      telemetry_.positions[static_cast<std::size_t>(3 * j + k)] = static_cast<float>(pose(k, j));
  options_.observer->observe(telemetry_);
}

void LiveSession::publish_dropped() {
  const std::uint64_t dropped = ring_.dropped();
  if (dropped == dropped_reported_) return;
  dropped_reported_ = dropped;
  fanout_.publish(sinks::OutgoingEvent{
      0, json_text(nlohmann::json{{"type", "dropped"},
                                  {"take", options_.take},
                                  {"frames", dropped},
                                  {"at_frame", segmenter_.frames()}})});
}

}  // namespace mocapseg::runtime
