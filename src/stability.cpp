#include "mocapseg/stability.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

namespace mocapseg {

namespace {

TakeFeatures prefix_of(const TakeFeatures& features, int frames) {
  TakeFeatures prefix;
  prefix.angles = features.angles.topRows(frames);
  prefix.distances = features.distances.topRows(frames);
  return prefix;
}

std::vector<int> detected_changes(const TakeFeatures& features, const SegmenterParams& params) {
  std::vector<int> frames;
  for (const PendingRegion& pending : detect_changes(features, params).regions.pending)
    frames.push_back(pending.provisional);
  return frames;
}

bool has_near(const std::vector<int>& frames, int frame, int tolerance) {
  return std::any_of(frames.begin(), frames.end(),
                     [&](int f) { return std::abs(f - frame) <= tolerance; });
}

}  // namespace

PrefixStability prefix_stability(const TakeFeatures& features, const SegmenterParams& params,
                                 const PrefixStabilityParams& stability) {
  if (stability.step < 1) throw std::invalid_argument("prefix_stability: step must be >= 1");
  const int frames = features.frames();
  std::vector<int> lengths;
  for (int n = std::min(frames, 2 * params.coarse.min_segment); n < frames; n += stability.step)
    lengths.push_back(n);
  lengths.push_back(frames);

  PrefixStability result;
  result.prefixes = static_cast<int>(lengths.size());
  const std::vector<int> whole = detected_changes(features, params);
  for (const int frame : whole) result.boundaries.push_back({frame, frames});
  std::vector<bool> seen_since(whole.size(), false);  // found in every prefix since stable_from
  for (const int n : lengths) {
    const std::vector<int> found = n == frames ? whole : detected_changes(prefix_of(features, n), params);
    for (std::size_t k = 0; k < whole.size(); ++k) {
      const bool present = has_near(found, whole[k], stability.tolerance);
      if (present && !seen_since[k]) result.boundaries[k].stable_from = n;
      seen_since[k] = present;
    }
    for (const int frame : found)
      if (!has_near(whole, frame, stability.tolerance) &&
          !has_near(result.transient, frame, stability.tolerance))
        result.transient.push_back(frame);
  }
  std::sort(result.transient.begin(), result.transient.end());
  return result;
}

}  // namespace mocapseg
