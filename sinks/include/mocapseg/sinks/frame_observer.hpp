// FrameObserver: per-frame data for a live view, which events do not carry (the detector's
// curves, the pose, latency). The runtime calls it on the segmenter's thread every few frames, so an observer
// copies and returns: no lock it could wait for, no I/O, no allocation.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace mocapseg::sinks {

/// What a take is, told once before its first frame.
struct TakeStart {
  std::string take;
  std::vector<int> parents;  ///< parent of each bone (-1 for the root): the stick figure's edges
  nlohmann::json params;     ///< the segmentation parameters, for the sidecar files
  /// What FrameTelemetry's curves are: {"names": [...], "max": scale top, "threshold": or null}
  nlohmann::json curves;
};

/// One frame's sample; trivially copyable, so a bounded ring of them never allocates.
struct FrameTelemetry {
  static constexpr int kMaxJoints = 64;  ///< CMU skeletons have 31 bones
  int take = 0;       ///< the number begin_take() returned for this frame's take
  int frame = 0;      ///< 0-based within the take, as in events
  double latency = 0;  ///< seconds from handover to processed
  std::uint64_t dropped = 0;  ///< frames the runtime's ring has dropped so far in this take
  /// Newest values of the detector's curves (TakeStart::curves says which) and their frame:
  /// smoothing or look-ahead delays them behind `frame`; -1 before the first.
  int curve_frame = -1;
  double curve_first = 0, curve_second = 0;
  int joints = 0;  ///< columns of `positions` in use
  std::array<float, 3 * kMaxJoints> positions{};  ///< metres, x y z per bone end (0: root)
};

class FrameObserver {
 public:
  virtual ~FrameObserver() = default;
  /// A take starts (on the thread that opens it, before its first frame). Returns the number
  /// its FrameTelemetry::take carries.
  virtual int begin_take(const TakeStart& start) = 0;
  /// The segmenter's thread: copy and return, never wait.
  virtual void observe(const FrameTelemetry& telemetry) noexcept = 0;
};

}  // namespace mocapseg::sinks
