// Per-frame versions of the offline signal steps: eq. (13)'s Gaussian smoothing and the extrema
// of coarse segmentation. Fed a whole signal, each gives exactly what its offline counterpart
// gives (gaussian_smooth, local_maxima / local_minima), with a bounded delay and no allocation
// per frame.
#pragma once

#include <Eigen/Dense>
#include <cstddef>
#include <optional>
#include <vector>

#include "mocapseg/coarse.hpp"
#include "mocapseg/ring_buffer.hpp"

namespace mocapseg {

/// gaussian_smooth one sample at a time. A frame's smoothed value needs the `delay()` frames
/// after it, so push() returns the value of the frame that many frames back; finish() gives the
/// last delay() frames with the kernel renormalised over the frames that exist, as
/// gaussian_smooth does at the end.
class OnlineGaussianSmoother {
 public:
  /// The kernel is gaussian_kernel(sigma) itself (sigma <= 0 gives the identity, delay 0).
  explicit OnlineGaussianSmoother(double sigma);

  /// Adds the next sample; returns the smoothed value of frame frames_pushed() - 1 - delay(),
  /// nothing while fewer than delay() + 1 samples have come.
  [[nodiscard]] std::optional<double> push(double sample) noexcept;

  /// Calls sink(value) for each frame push() has not returned yet, in order, then resets for a
  /// new signal. Allocation-free if the sink is.
  template <class Sink>
  void finish(Sink&& sink) {
    const std::size_t first = frames_ > radius_ ? frames_ - radius_ : 0;
    for (std::size_t frame = first; frame < frames_; ++frame) sink(smoothed(frame));
    reset();
  }
  /// The same, collected.
  [[nodiscard]] std::vector<double> finish();

  /// Forgets the signal.
  void reset() noexcept;

  /// Frames between a sample's arrival and its smoothed value: ceil(3 sigma).
  [[nodiscard]] int delay() const noexcept { return static_cast<int>(radius_); }
  /// Samples pushed since construction or the last finish()/reset().
  [[nodiscard]] std::size_t frames_pushed() const noexcept { return frames_; }

 private:
  // Smoothed value of `frame` from the samples pushed so far; needs frame - delay() and every
  // later frame up to frame + delay() (or the last) in the ring.
  [[nodiscard]] double smoothed(std::size_t frame) const noexcept;

  Eigen::VectorXd kernel_;
  std::size_t radius_;
  RingBuffer<double> samples_;  // the last 2 * radius_ + 1 samples
  std::size_t frames_ = 0;
};

/// Minimum and maximum of the last `window` samples in O(1) amortised per sample: two monotonic
/// queues in fixed-capacity storage (allocated once), for eq. (14)'s range over a window.
class SlidingRange {
 public:
  explicit SlidingRange(std::size_t window);
  void push(double value) noexcept;
  [[nodiscard]] double low() const noexcept { return low_.front().value; }
  [[nodiscard]] double high() const noexcept { return high_.front().value; }

 private:
  struct Entry {
    std::size_t frame;
    double value;
  };
  /// A deque over a ring of `window` entries; values in it are monotonic, so a new sample pops
  /// the entries it dominates from the back and expired ones leave from the front.
  class MonotonicQueue {
   public:
    explicit MonotonicQueue(std::size_t capacity) : entries_(capacity) {}
    template <class Dominates>
    void push(Entry entry, std::size_t oldest_frame, Dominates dominates) noexcept {
      while (size_ > 0 && dominates(entry.value, back().value)) --size_;
      while (size_ > 0 && front().frame < oldest_frame) pop_front();
      entries_[(head_ + size_) % entries_.size()] = entry;
      ++size_;
    }
    [[nodiscard]] const Entry& front() const noexcept { return entries_[head_]; }

   private:
    [[nodiscard]] const Entry& back() const noexcept {
      return entries_[(head_ + size_ - 1) % entries_.size()];
    }
    void pop_front() noexcept {
      head_ = (head_ + 1) % entries_.size();
      --size_;
    }
    std::vector<Entry> entries_;
    std::size_t head_ = 0, size_ = 0;
  };

  std::size_t window_;
  std::size_t frames_ = 0;
  MonotonicQueue low_, high_;
};

/// An extremum with the frame whose sample confirmed it.
struct ConfirmedExtremum {
  Extremum extremum;
  int confirmed_at = 0;
  /// Frames between the extremum and its confirmation: 1 without hysteresis, otherwise until
  /// the signal has fallen by the hysteresis after it.
  [[nodiscard]] int delay() const noexcept { return confirmed_at - extremum.frame; }
};

/// local_maxima (sign +1) or local_minima (sign -1) one sample at a time, frames counted from 0.
/// A frame becomes a candidate when the next sample shows it is a peak (above its left
/// neighbour, not exceeded by its right one). Without hysteresis it is confirmed then. With
/// hysteresis h it is kept pending if the signal has fallen by h before it since the last
/// confirmation (equivalent, for the extrema kept, to local_peaks' "since the last frame at or
/// above it") and no peak is already pending (a pending peak is at least as high, so the new one
/// fails the test offline too); it is dropped when a later sample exceeds it and confirmed by
/// the first sample at least h below it. State: three numbers and one pending peak.
class OnlineExtrema {
 public:
  /// Throws std::invalid_argument when hysteresis is negative or NaN or sign is not +1 or -1.
  OnlineExtrema(double hysteresis, int sign);
  [[nodiscard]] static OnlineExtrema maxima(double hysteresis) { return {hysteresis, +1}; }
  [[nodiscard]] static OnlineExtrema minima(double hysteresis) { return {hysteresis, -1}; }

  /// Adds the next sample (frame frames_pushed() before the call); returns the extremum it
  /// confirms, if any (at most one per sample).
  [[nodiscard]] std::optional<ConfirmedExtremum> push(double value) noexcept;

  /// Ends the signal and resets for a new one. Nothing more can be confirmed: the last frame is
  /// never a candidate and a pending peak has not fallen by h, so local_peaks drops it too.
  void finish() noexcept;

  /// The candidate waiting for its fall, if any.
  [[nodiscard]] const std::optional<Extremum>& pending() const noexcept { return pending_; }
  [[nodiscard]] int frames_pushed() const noexcept { return frames_; }
  [[nodiscard]] double hysteresis() const noexcept { return hysteresis_; }
  [[nodiscard]] int sign() const noexcept { return sign_ > 0 ? +1 : -1; }

 private:
  double hysteresis_;
  double sign_;  // +1 or -1: the filter looks for maxima of sign_ * value
  int frames_ = 0;
  double previous_ = 0;         // sign_ * sample of frame frames_ - 1
  double before_previous_ = 0;  // sign_ * sample of frame frames_ - 2
  double low_;                  // lowest sign_ * sample since the last confirmation (inclusive)
  std::optional<Extremum> pending_;
};

}  // namespace mocapseg
