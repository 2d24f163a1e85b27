// How causal a change detector is: its detection stage run on growing prefixes of a take, as a
// stream that re-ran it on everything seen so far would run it. A detector with a bounded
// look-ahead finds each boundary a fixed delay after it and keeps it; one with global steps (the
// paper's whole-take PPCA and [0, 180] range, Method::paper_whole_take) moves and drops
// boundaries as the take goes on. Method::paper's detection stage is its whole stream
// (detect_changes), so its prefixes report the boundaries that stream keeps.
#pragma once

#include <vector>

#include "mocapseg/features.hpp"
#include "mocapseg/segmenter.hpp"

namespace mocapseg {

struct PrefixStabilityParams {
  int step = 30;       ///< frames between prefixes (0.25 s, the stream's re-solve cadence)
  int tolerance = 60;  ///< a prefix's change within this many frames is the same change (0.5 s)
};

struct StableBoundary {
  int frame = 0;        ///< a change the detector finds on the whole take (provisional frame)
  int stable_from = 0;  ///< the shortest prefix from which every longer one finds it
};

struct PrefixStability {
  std::vector<StableBoundary> boundaries;
  /// Changes some prefix found that the whole take does not (within the tolerance of each other
  /// counted once): what a re-running stream would announce, then take back.
  std::vector<int> transient;
  int prefixes = 0;
};

/// Prefixes of 2 * min_segment frames, then every `step` frames, up to the whole take. Throws
/// std::invalid_argument for a method without a detection stage (pca, ppca) or step < 1.
[[nodiscard]] PrefixStability prefix_stability(const TakeFeatures& features,
                                               const SegmenterParams& params,
                                               const PrefixStabilityParams& stability);

}  // namespace mocapseg
