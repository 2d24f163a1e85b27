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

/// Confirmed once its window is known, and at the latest when final.
int clamped_confirmation(int confirmation, int half_width, int delay) {
  return confirmation <= 0 ? delay : std::clamp(confirmation, std::max(half_width, 1), delay);
}

}  // namespace

ScorePeakPicker::ScorePeakPicker(double threshold, int min_separation, int max_half_width,
                                 int confirmation, int max_reach_before)
    : threshold_(threshold),
      min_separation_(checked_separation(min_separation)),
      max_half_width_(clamped_half_width(min_separation, max_half_width)),
      reach_before_(max_reach_before < 0 ? max_half_width_
                                         : std::min(max_reach_before, min_separation_ - 1)),
      delay_(min_separation_ - 1),
      confirmation_(clamped_confirmation(confirmation, max_half_width_, delay_)),
      values_(static_cast<std::size_t>(delay_ + reach_before_ + 1)) {}

std::optional<ScorePeakPicker::Update> ScorePeakPicker::push(double value) {
  values_.push_back(value);
  const int now = frames_++;
  std::optional<Update> result;
  if (peak_ >= 0 && now - peak_ < min_separation_ && value > at(peak_)) {
    // A higher value this close displaces the peak; one confirmed already is superseded.
    result = Update{candidate(now, now), confirmed_, confirmed_, false, false};
    peak_ = now;
    confirmed_ = false;
  } else if (peak_ < 0 && now >= 1 && value >= threshold_ && beats_the_values_before(now)) {
    peak_ = now;
    confirmed_ = false;
    result = Update{candidate(now, now), true, false, false, false};
  }
  if (peak_ < 0) return result;
  const bool confirm = !confirmed_ && now - peak_ == confirmation_;
  const bool final = now - peak_ == delay_;  // nothing within the separation can displace it now
  if (confirm || final) {
    result = Update{candidate(peak_, now), result && result->fresh, result && result->supersedes,
                    true, final};
    confirmed_ = true;
    if (final) peak_ = -1;
  }
  return result;
}

std::optional<ScorePeakPicker::Update> ScorePeakPicker::finish() {
  const int peak = peak_;
  peak_ = -1;
  if (peak < 0 || peak + 1 >= frames_) return std::nullopt;
  return Update{candidate(peak, frames_ - 1), false, false, true, true};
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
  while (first > 0 && peak - first < reach_before_ && at(first - 1) >= half) --first;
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
