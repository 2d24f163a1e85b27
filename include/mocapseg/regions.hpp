// Confidence and pending regions (paper section 4) from the candidates of the two feature sets.
#pragma once

#include <vector>

#include "mocapseg/coarse.hpp"
#include "mocapseg/types.hpp"

namespace mocapseg {

struct RegionParams {
  /// Angle and distance candidates closer than this (frames) are one change seen by both
  /// features (METHOD.md 4 open point: the paper assumes equal counts). 1 s: a behaviour change
  /// takes about one motion cycle, and two distinct changes within a second are not segments.
  int pair_gap = 120;
  /// Keep a candidate only one feature set found (true), or ask both to agree (false).
  bool keep_unpaired = true;
};

/// One change: the pending region where the boundary lies and its provisional frame.
struct PendingRegion {
  Interval frames;
  int provisional = 0;
  bool angle = false;     ///< seen by the angle features
  bool distance = false;  ///< seen by the distance features
};

struct Regions {
  std::vector<Interval> confidence;    ///< confidence[k] and confidence[k+1] flank pending[k]
  std::vector<PendingRegion> pending;
};

/// Pairs candidates nearest-first within pair_gap (order-preserving, one-to-one). A paired change's
/// pending region spans both boundaries, [min, max - 1] as in the paper's Seq1 example, widened to
/// the overlap of the two candidate windows; an unpaired candidate (a change one feature set sees,
/// such as a twist that barely moves the angle features) keeps its own window as pending region.
/// Pending regions never touch: each confidence region keeps at least one frame.
[[nodiscard]] Regions build_regions(const std::vector<Candidate>& angle,
                                    const std::vector<Candidate>& distance, int frames,
                                    const RegionParams& params);

/// The pending region of one change seen by both feature sets (see build_regions).
[[nodiscard]] PendingRegion paired_region(const Candidate& angle, const Candidate& distance);

/// Clips two neighbouring pending regions (left before right) apart where they touch or
/// overlap, at the midpoint of their provisional frames, so the confidence region between them
/// keeps a frame. Offline and the stream separate pending regions with it.
void separate_neighbours(PendingRegion& left, PendingRegion& right);

/// The regions around a list of pending regions: sorted, separated (separate_neighbours) and
/// clipped to the take, with a confidence region before, between and after them.
[[nodiscard]] Regions regions_around(std::vector<PendingRegion> pending, int frames);
/// Regions of a detector that fuses both feature sets into one candidate list: each candidate's
/// window is its pending region (seen by both sets).
[[nodiscard]] Regions build_fused_regions(const std::vector<Candidate>& candidates, int frames);

/// Index pairs (i, j) matching a[i] to b[j] with |a[i] - b[j]| <= tolerance: nearest pairs first,
/// one-to-one and order-preserving (no two pairs cross). Both inputs sorted ascending.
[[nodiscard]] std::vector<std::pair<int, int>> match_nearest(const std::vector<int>& a,
                                                             const std::vector<int>& b,
                                                             int tolerance);

}  // namespace mocapseg
