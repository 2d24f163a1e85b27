// Refinement of pending regions (paper section 4.2): GMMs of the neighbouring confidence regions,
// per feature set, decide where inside a pending region the boundary lies.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "mocapseg/features.hpp"
#include "mocapseg/gmm.hpp"
#include "mocapseg/regions.hpp"

namespace mocapseg {

enum class RefineMode {
  halves,      ///< paper Table 2: each half of the pending region goes to one neighbour
  likelihood,  ///< the split frame maximising the summed log-likelihood of both feature sets
  nearest,     ///< the same split, each frame scored by its distance to the nearest pose of
               ///< each neighbour (both feature sets)
  none,        ///< keep the provisional frame
};
[[nodiscard]] RefineMode parse_refine_mode(const std::string& name);
[[nodiscard]] std::string to_string(RefineMode mode);

struct RefineParams {
  /// Default: the nearest-pose split. A cyclic behaviour's poses lie on a loop that a 3-component
  /// GMM smears over; the nearest pose of each neighbour says which one a frame continues. On the
  /// labelled takes it places the recurrence detector's boundaries closer to the human cuts than
  /// the likelihood split does on every take (README). Table 2's halves can only put a boundary
  /// at the start, middle or end of a pending region (docs/open-points.md).
  RefineMode mode = RefineMode::nearest;
  GmmParams gmm;
  /// Frames of a confidence region nearest the pending region that model it (2 s); 0 = the whole
  /// region (the paper; the streaming segmenter refuses it). The stream's refinement and
  /// verification model these frames too, so offline is the stream run to its end; it also keeps
  /// the cost independent of segment length, and models a behaviour as it is next to the
  /// boundary rather than as it drifted far from it.
  int context = 240;
  /// The nearest-pose split compares poses in motion: each frame with the change that led to it
  /// over this many frames (0.2 s, the recurrence detector's exclusion) when scored under the
  /// left neighbour, and with the change that follows it when scored under the right one. A
  /// frame then joins the behaviour whose motion it continues, not just one that passed through
  /// its pose: a jumping jack and a stand share their pose, not their motion. 0 = poses only
  /// (the split until 2026-12-18).
  int motion_lag = 24;
  /// The motion's weight beside the pose: 1 counts a pose change over motion_lag frames as much
  /// as the same difference between two poses (both in radians or metres).
  double motion_weight = 1.0;
};

/// Table 2 for one half X: true if it belongs to region k, false for k+1. Arguments are
/// log P(X | theta) for the angle (a) and distance (d) GMMs of regions k and k+1. Cases 3 and 4
/// compare likelihood ratios; in logs both reduce to the sign of the summed log ratio.
[[nodiscard]] bool half_belongs_to_left(double a_left, double a_right, double d_left,
                                        double d_right);

/// Per-frame scores under the left and right neighbours of one pending region, per feature set:
/// log-likelihoods under their GMMs (likelihood, halves) or minus the distance to their nearest
/// pose (nearest). left[i], right[i] are for frame pending.start + i.
struct PendingLikelihoods {
  std::vector<double> angle_left, angle_right, distance_left, distance_right;
};

/// The frames refinement models around pending region k: the `context` frames of each
/// neighbouring confidence region nearest it (all of a shorter one), and the pending region.
[[nodiscard]] Interval refinement_neighbourhood(const Regions& regions, std::size_t k, int context);

/// Refined boundary frame of every pending region: the first frame of the right neighbour.
[[nodiscard]] std::vector<int> refine_boundaries(const TakeFeatures& features,
                                                 const Regions& regions,
                                                 const RefineParams& params);

/// One pending region refined from its per-frame likelihoods (shared by offline and streaming).
[[nodiscard]] int refine_one(const Interval& pending, const PendingLikelihoods& likelihoods,
                             RefineMode mode, int provisional);

}  // namespace mocapseg
