#include "mocapseg/coarse.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mocapseg {

namespace {

/// Extrema of sign * signal; hysteresis asks the signal to fall that far on both sides: on the
/// left since the last frame at or above the peak, on the right before it is exceeded.
std::vector<Extremum> local_peaks(const Eigen::VectorXd& signal, double sign, double hysteresis) {
  std::vector<Extremum> peaks;
  const auto n = static_cast<int>(signal.size());
  for (int t = 1; t + 1 < n; ++t) {
    const double value = sign * signal[t];
    if (!(value > sign * signal[t - 1] && value >= sign * signal[t + 1])) continue;
    if (hysteresis > 0) {
      const auto falls_by = [&](int step) {
        for (int s = t + step; s >= 0 && s < n; s += step) {
          const double other = sign * signal[s];
          // Leftwards an equal value ends the search too: of equal peaks with no fall of h
          // between them only the first is kept. Keeping them all (the earlier `>` only) made
          // the streaming filter hold an unbounded list of equal pending peaks; with this, one
          // pending peak suffices and OnlineExtrema confirms exactly these extrema.
          if (other > value || (step < 0 && other == value)) return false;
          if (value - other >= hysteresis) return true;
        }
        return false;
      };
      if (!falls_by(-1) || !falls_by(+1)) continue;
    }
    peaks.push_back({t, signal[t]});
  }
  return peaks;
}

Candidate candidate_between(int left, int right) {
  return {left + (right - left) / 2, {left, right}};
}

Eigen::RowVectorXd mean_of(const Eigen::MatrixXd& signal, int first, int last) {
  return signal.middleRows(first, last - first + 1).colwise().mean();
}

}  // namespace

std::vector<Extremum> local_maxima(const Eigen::VectorXd& signal, double hysteresis) {
  return local_peaks(signal, +1.0, hysteresis);
}

std::vector<Extremum> local_minima(const Eigen::VectorXd& signal, double hysteresis) {
  return local_peaks(signal, -1.0, hysteresis);
}

RunTest parse_run_test(const std::string& name) {
  if (name == "std") return RunTest::std_dev;
  if (name == "deviation") return RunTest::deviation;
  if (name == "literal") return RunTest::literal;
  throw std::invalid_argument("unknown run test '" + name + "' (std, deviation, literal)");
}

std::string to_string(RunTest test) {
  switch (test) {
    case RunTest::std_dev: return "std";
    case RunTest::deviation: return "deviation";
    case RunTest::literal: return "literal";
  }
  return "?";
}

std::optional<Candidate> RunWalker::push(const Extremum& extremum) noexcept {
  ++count_;
  sum_ += extremum.value;
  sum_squares_ += extremum.value * extremum.value;
  const Extremum previous = previous_;
  previous_ = extremum;
  if (count_ < 2) return std::nullopt;
  const double mean = sum_ / count_;
  const double std_dev = std::sqrt(std::max(0.0, sum_squares_ / count_ - mean * mean));
  bool passes = false;
  switch (test_) {
    case RunTest::std_dev: passes = std_dev > tval_; break;
    case RunTest::deviation: passes = std::abs(extremum.value - mean) > tval_; break;
    case RunTest::literal: passes = std::abs(std_dev - mean) > tval_; break;
  }
  if (!passes) return std::nullopt;
  count_ = 1;  // the run restarts at the newest extremum
  sum_ = extremum.value;
  sum_squares_ = extremum.value * extremum.value;
  return candidate_between(previous.frame, extremum.frame);
}

void CutMerger::push(const Candidate& cut) {
  if (!candidates_.empty() && cut.window.start <= candidates_.back().window.end &&
      cut.window.end >= candidates_.back().window.start) {
    const Interval& last = candidates_.back().window;
    const Interval overlap{std::max(last.start, cut.window.start), std::min(last.end, cut.window.end)};
    candidates_.back() = candidate_between(overlap.start, overlap.end);
    return;
  }
  candidates_.push_back(cut);
}

void CutMerger::keep_only_last() {
  if (candidates_.size() > 1) candidates_.erase(candidates_.begin(), candidates_.end() - 1);
}

std::vector<Candidate> cut_extrema(const std::vector<Extremum>& extrema,
                                   const CoarseParams& params) {
  std::vector<Candidate> cuts;
  RunWalker walker(params);
  for (const Extremum& extremum : extrema)
    if (const auto cut = walker.push(extremum)) cuts.push_back(*cut);
  return cuts;
}

std::vector<Candidate> combine_cuts(std::vector<Candidate> maxima_cuts,
                                    std::vector<Candidate> minima_cuts,
                                    const Eigen::VectorXd& signal, const CoarseParams& params) {
  std::vector<Candidate> all = std::move(maxima_cuts);
  all.insert(all.end(), minima_cuts.begin(), minima_cuts.end());
  std::sort(all.begin(), all.end(),
            [](const Candidate& a, const Candidate& b) { return a.window.start < b.window.start; });
  CutMerger merger;
  for (const Candidate& cut : all) merger.push(cut);
  return enforce_min_segment(std::move(merger.candidates()), signal, params.min_segment);
}

std::vector<Candidate> enforce_min_segment(std::vector<Candidate> candidates,
                                           const Eigen::MatrixXd& signal, int min_frames) {
  const auto frames = static_cast<int>(signal.rows());
  while (!candidates.empty()) {
    // Segment k runs from boundary k-1 (or 0) to boundary k - 1 (or the end).
    const auto start_of = [&](std::size_t k) { return k == 0 ? 0 : candidates[k - 1].frame; };
    const auto end_of = [&](std::size_t k) {
      return k == candidates.size() ? frames - 1 : candidates[k].frame - 1;
    };
    std::size_t shortest = 0;
    for (std::size_t k = 1; k <= candidates.size(); ++k)
      if (end_of(k) - start_of(k) < end_of(shortest) - start_of(shortest)) shortest = k;
    if (end_of(shortest) - start_of(shortest) + 1 >= min_frames) break;
    // Remove the boundary on the side of the neighbour with the closer mean level.
    std::size_t remove = shortest == 0 ? 0 : shortest - 1;
    if (shortest > 0 && shortest < candidates.size()) {
      const Eigen::RowVectorXd level = mean_of(signal, start_of(shortest), end_of(shortest));
      const Eigen::RowVectorXd left = mean_of(signal, start_of(shortest - 1), end_of(shortest - 1));
      const Eigen::RowVectorXd right =
          mean_of(signal, start_of(shortest + 1), end_of(shortest + 1));
      remove = (level - left).norm() <= (level - right).norm() ? shortest - 1 : shortest;
    }
    candidates.erase(candidates.begin() + static_cast<std::ptrdiff_t>(remove));
  }
  return candidates;
}

std::vector<int> enforce_min_segment(const std::vector<int>& boundaries,
                                     const Eigen::MatrixXd& signal, int min_frames) {
  std::vector<Candidate> candidates;
  for (const int b : boundaries) candidates.push_back({b, {b, b}});
  std::vector<int> kept;
  for (const Candidate& c : enforce_min_segment(std::move(candidates), signal, min_frames))
    kept.push_back(c.frame);
  return kept;
}

std::vector<Candidate> coarse_segment(const Eigen::VectorXd& normalised,
                                      const CoarseParams& params) {
  return combine_cuts(cut_extrema(local_maxima(normalised, params.hysteresis), params),
                      cut_extrema(local_minima(normalised, params.hysteresis), params),
                      normalised, params);
}

}  // namespace mocapseg
