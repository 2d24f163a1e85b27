// Nearest-rank percentiles, the one rule every report uses (eval's delays, latency, benchmarks).
#pragma once

#include <algorithm>
#include <vector>

namespace mocapseg {

/// The element of rank round(q * (n - 1)) in ascending order (q in [0, 1]); 0 for no values.
/// Always one of the values: a percentile of frame counts is a frame count.
template <class T>
[[nodiscard]] T percentile(std::vector<T> values, double q) {
  if (values.empty()) return T{};
  const auto rank = static_cast<std::size_t>(q * static_cast<double>(values.size() - 1) + 0.5);
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(rank), values.end());
  return values[rank];
}

}  // namespace mocapseg
