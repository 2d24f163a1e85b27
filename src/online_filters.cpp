#include "mocapseg/online_filters.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

#include "mocapseg/ccf.hpp"

namespace mocapseg {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

}  // namespace

OnlineGaussianSmoother::OnlineGaussianSmoother(double sigma)
    : kernel_(gaussian_kernel(sigma)),
      radius_(static_cast<std::size_t>((kernel_.size() - 1) / 2)),
      samples_(2 * radius_ + 1) {}

std::optional<double> OnlineGaussianSmoother::push(double sample) noexcept {
  samples_.push_back(sample);
  ++frames_;
  if (frames_ <= radius_) return std::nullopt;
  return smoothed(frames_ - 1 - radius_);
}

std::vector<double> OnlineGaussianSmoother::finish() {
  std::vector<double> values;
  values.reserve(std::min(frames_, radius_));
  finish([&values](double value) { values.push_back(value); });
  return values;
}

void OnlineGaussianSmoother::reset() noexcept {
  samples_.clear();
  frames_ = 0;
}

double OnlineGaussianSmoother::smoothed(std::size_t frame) const noexcept {
  // Same weights and normalisation as gaussian_smooth: the kernel truncated to the frames that
  // exist, divided by the sum of the weights used.
  const std::size_t first = frame > radius_ ? frame - radius_ : 0;
  const std::size_t last = std::min(frames_ - 1, frame + radius_);
  const std::size_t oldest = frames_ - samples_.size();  // frame of samples_[0]
  double weighted = 0;
  double weight = 0;
  for (std::size_t s = first; s <= last; ++s) {
    const double w = kernel_[static_cast<Eigen::Index>(s + radius_ - frame)];
    weighted += w * samples_[s - oldest];
    weight += w;
  }
  return weighted / weight;
}

OnlineExtrema::OnlineExtrema(double hysteresis, int sign)
    : hysteresis_(hysteresis), sign_(static_cast<double>(sign)), low_(kInfinity) {
  if (!(hysteresis >= 0))
    throw std::invalid_argument("extremum hysteresis must be >= 0, got " +
                                std::to_string(hysteresis));
  if (sign != 1 && sign != -1)
    throw std::invalid_argument("extremum sign must be +1 or -1, got " + std::to_string(sign));
}

std::optional<ConfirmedExtremum> OnlineExtrema::push(double value) noexcept {
  const double key = sign_ * value;
  const int frame = frames_++;
  // This sample decides whether the previous frame is a peak (local_peaks' comparisons). A peak
  // arriving while another is pending is not higher (it would have dropped the pending one), and
  // the signal has not fallen by h since that one, so local_peaks rejects it as well.
  if (frame >= 2 && !pending_ && previous_ > before_previous_ && previous_ >= key &&
      previous_ - low_ >= hysteresis_)
    pending_ = Extremum{frame - 1, sign_ * previous_};

  std::optional<ConfirmedExtremum> confirmed;
  if (pending_) {
    const double peak = sign_ * pending_->value;
    if (key > peak) {
      pending_.reset();  // exceeded before falling by h
    } else if (peak - key >= hysteresis_) {
      confirmed = ConfirmedExtremum{*pending_, frame};
      pending_.reset();
      // The next peak must fall by h on its left after this point: the search restarts here.
      low_ = key;
    }
  }
  if (!confirmed && key < low_) low_ = key;  // `<` skips NaN, as local_peaks' comparisons do
  before_previous_ = previous_;
  previous_ = key;
  return confirmed;
}

void OnlineExtrema::finish() noexcept {
  frames_ = 0;
  previous_ = 0;
  before_previous_ = 0;
  low_ = kInfinity;
  pending_.reset();
}

SlidingRange::SlidingRange(std::size_t window)
    : window_(window == 0 ? 1 : window), low_(window_), high_(window_) {}

void SlidingRange::push(double value) noexcept {
  const std::size_t oldest = frames_ + 1 > window_ ? frames_ + 1 - window_ : 0;
  low_.push({frames_, value}, oldest, [](double a, double b) { return a <= b; });
  high_.push({frames_, value}, oldest, [](double a, double b) { return a >= b; });
  ++frames_;
}

}  // namespace mocapseg
