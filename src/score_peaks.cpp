#include "mocapseg/score_peaks.hpp"

#include <algorithm>
#include <stdexcept>

namespace mocapseg {

namespace {

/// A peak needs one frame after it to show it is one (the curve's last frame never is).
int checked_separation(int min_separation) { return std::max(min_separation, 2); }

/// A window reaching past the separation would need values the picker no longer weighs.
int clamped_half_width(int min_separation, int max_half_width) {
  if (max_half_width < 0) throw std::invalid_argument("score peaks: max_half_width < 0");
  return std::min(max_half_width, checked_separation(min_separation) - 1);
}

int clamped_confirmation(int min_separation, int confirmation) {
  const int longest = checked_separation(min_separation) - 1;
  return confirmation >= 1 && confirmation <= longest ? confirmation : longest;
}

}  // namespace

ScorePeakPicker::ScorePeakPicker(double threshold, int min_separation, int max_half_width,
                                 int confirmation)
    : threshold_(threshold),
      min_separation_(checked_separation(min_separation)),
      max_half_width_(clamped_half_width(min_separation, max_half_width)),
      confirmation_(clamped_confirmation(min_separation, confirmation)),
      delay_(std::max(confirmation_, max_half_width_)),
      // The values a new peak is weighed against, or those a final one's window reaches.
      values_(static_cast<std::size_t>(std::max(min_separation_, delay_ + max_half_width_ + 1))) {}

std::optional<ScorePeakPicker::Update> ScorePeakPicker::push(double value) {
  values_.push_back(value);
  const int now = frames_++;
  std::optional<Update> result;
  if (peak_ >= 0 && now - peak_ <= confirmation_ && value > at(peak_)) {
    peak_ = now;  // a higher value this close displaces the peak
    result = Update{candidate(now, now), false, false};
  } else if (peak_ < 0 && now >= std::max(1, shadow_end_) && value >= threshold_ &&
             beats_the_values_before(now)) {
    peak_ = now;
    result = Update{candidate(now, now), true, false};
  }
  if (peak_ >= 0 && now - peak_ == delay_) {  // nothing can displace it now, and its window is known
    result = Update{candidate(peak_, now), result && result->fresh, true};
    shadow_end_ = peak_ + min_separation_;
    peak_ = -1;
  }
  return result;
}

std::optional<ScorePeakPicker::Update> ScorePeakPicker::finish() {
  const int peak = peak_;
  peak_ = -1;
  if (peak < 0 || peak + 1 >= frames_) return std::nullopt;
  return Update{candidate(peak, frames_ - 1), false, true};
}

bool ScorePeakPicker::beats_the_values_before(int frame) const {
  const int first = std::max(frame - min_separation_ + 1, 0);
  const double value = at(frame);
  for (int t = first; t < frame; ++t)
    if (at(t) >= value) return false;
  return true;
}

Candidate ScorePeakPicker::candidate(int peak, int last_known) const {
  const double half = 0.5 * at(peak);
  int first = peak, last = peak;
  while (first > 0 && peak - first < max_half_width_ && at(first - 1) >= half) --first;
  while (last < last_known && last - peak < max_half_width_ && at(last + 1) >= half) ++last;
  return {peak, {first, last}};
}

std::vector<Candidate> score_peaks(const Eigen::VectorXd& score, ScorePeakPicker picker) {
  std::vector<Candidate> peaks;
  const auto keep = [&](const std::optional<ScorePeakPicker::Update>& update) {
    if (update && update->final) peaks.push_back(update->candidate);
  };
  for (const double value : score) keep(picker.push(value));
  keep(picker.finish());
  return peaks;
}

}  // namespace mocapseg
