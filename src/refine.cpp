#include "mocapseg/refine.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <utility>
#include <stdexcept>

namespace mocapseg {

RefineMode parse_refine_mode(const std::string& name) {
  if (name == "halves") return RefineMode::halves;
  if (name == "likelihood") return RefineMode::likelihood;
  if (name == "nearest") return RefineMode::nearest;
  if (name == "none") return RefineMode::none;
  throw std::invalid_argument("unknown refine mode '" + name +
                              "' (halves, likelihood, nearest, none)");
}

std::string to_string(RefineMode mode) {
  switch (mode) {
    case RefineMode::halves: return "halves";
    case RefineMode::likelihood: return "likelihood";
    case RefineMode::nearest: return "nearest";
    case RefineMode::none: return "none";
  }
  return "?";
}

bool half_belongs_to_left(double a_left, double a_right, double d_left, double d_right) {
  const bool a_says_left = a_left >= a_right;
  const bool d_says_left = d_left >= d_right;
  if (a_says_left == d_says_left) return a_says_left;                    // cases 1 and 2
  if (a_says_left) return (a_left - a_right) >= (d_right - d_left);      // case 3
  return !((a_right - a_left) >= (d_left - d_right));                    // case 4
}

namespace {

double sum_range(const std::vector<double>& values, std::size_t first, std::size_t last) {
  double total = 0;
  for (std::size_t i = first; i < last; ++i) total += values[i];
  return total;
}

int refine_by_halves(const Interval& pending, const PendingLikelihoods& l) {
  const auto n = static_cast<std::size_t>(pending.length());
  const std::size_t middle = n / 2;
  const auto belongs_left = [&](std::size_t first, std::size_t last) {
    return half_belongs_to_left(sum_range(l.angle_left, first, last),
                                sum_range(l.angle_right, first, last),
                                sum_range(l.distance_left, first, last),
                                sum_range(l.distance_right, first, last));
  };
  const bool first_left = middle == 0 || belongs_left(0, middle);
  const bool second_left = belongs_left(middle, n);
  if (first_left && second_left) return pending.end + 1;
  if (!first_left && !second_left) return pending.start;
  // Left-then-right, or the contradictory right-then-left: the middle is all the halves can say.
  return pending.start + static_cast<int>(middle);
}

/// The likelihood and nearest-pose splits: the frame b maximising the per-frame scores of the
/// left neighbour before b plus those of the right neighbour from b on.
int split_maximising_score(const Interval& pending, const PendingLikelihoods& l) {
  const auto n = static_cast<std::size_t>(pending.length());
  // score(b) = sum_{i<b} left_i + sum_{i>=b} right_i; start from b = 0 and add left_i - right_i.
  double score = 0;
  for (std::size_t i = 0; i < n; ++i) score += l.angle_right[i] + l.distance_right[i];
  double best = score;
  std::size_t best_split = 0;
  for (std::size_t i = 0; i < n; ++i) {
    score += (l.angle_left[i] + l.distance_left[i]) - (l.angle_right[i] + l.distance_right[i]);
    if (score > best) {
      best = score;
      best_split = i + 1;
    }
  }
  return pending.start + static_cast<int>(best_split);
}

/// Rows of the confidence region that train its GMM: the `context` frames nearest the pending
/// region (at its end when the pending region comes after it).
Interval training_rows(const Interval& region, bool pending_is_after, int context) {
  if (context <= 0 || region.length() <= context) return region;
  return pending_is_after ? Interval{region.end - context + 1, region.end}
                          : Interval{region.start, region.start + context - 1};
}

Gmm fit_rows(const FeatureMatrix& features, const Interval& rows, const GmmParams& params) {
  const Eigen::MatrixXd samples = features.middleRows(rows.start, rows.length());
  return Gmm::fit(samples, params);
}

std::vector<double> frame_log_densities(const Gmm& model, const FeatureMatrix& features,
                                        const Interval& rows) {
  std::vector<double> densities;
  densities.reserve(static_cast<std::size_t>(rows.length()));
  for (int t = rows.start; t <= rows.end; ++t)
    densities.push_back(model.log_density(features.row(t).transpose()));
  return densities;
}

/// Which way a pose's motion is measured: the left neighbour is the behaviour a frame would
/// continue, so its motion there is the one that led to it; the right neighbour is the one a
/// frame would begin, so its motion there is the one that follows it. Neither crosses the split
/// whose sides it scores, so an abrupt change (a splice, a jump cut) is placed to the frame.
enum class MotionSide { arriving, leaving };

/// The rows' poses and, with a lag, each pose's motion beside it: its change over `lag` frames
/// arriving at it or leaving it, times `weight`. Indices are held inside `within`, so that the
/// same rows give the same values whether the matrix is the whole take (offline) or the stream's
/// snapshot of the neighbourhood.
Eigen::MatrixXd poses_in_motion(const FeatureMatrix& features, const Interval& rows,
                                const Interval& within, MotionSide side,
                                const RefineParams& params) {
  const Eigen::MatrixXd poses = features.middleRows(rows.start, rows.length());
  if (params.motion_lag <= 0) return poses;
  Eigen::MatrixXd augmented(poses.rows(), 2 * poses.cols());
  augmented.leftCols(poses.cols()) = poses;
  for (int t = rows.start; t <= rows.end; ++t) {
    const int from = side == MotionSide::arriving ? std::max(t - params.motion_lag, within.start) : t;
    const int to = side == MotionSide::leaving ? std::min(t + params.motion_lag, within.end) : t;
    augmented.row(t - rows.start).rightCols(poses.cols()) =
        params.motion_weight * (features.row(to) - features.row(from));
  }
  return augmented;
}

/// Per frame of `rows`, minus the distance to its nearest pose in motion among the `training`
/// rows: the log-density of a nearest-neighbour model, up to the terms every frame shares.
/// `span` holds every frame the refinement sees (both neighbours and the pending region).
std::vector<double> frame_nearest_scores(const FeatureMatrix& features, const Interval& training,
                                         const Interval& rows, const Interval& span,
                                         MotionSide side, const RefineParams& params) {
  const Eigen::MatrixXd model = poses_in_motion(features, training, training, side, params);
  const Eigen::MatrixXd queries = poses_in_motion(features, rows, span, side, params);
  std::vector<double> scores;
  scores.reserve(static_cast<std::size_t>(rows.length()));
  for (Eigen::Index i = 0; i < queries.rows(); ++i)
    scores.push_back(-std::sqrt((model.rowwise() - queries.row(i)).rowwise().squaredNorm().minCoeff()));
  return scores;
}

/// Per-frame scores of one feature set under the left and right neighbours' models.
std::pair<std::vector<double>, std::vector<double>> side_scores(const FeatureMatrix& features,
                                                                const Interval& left,
                                                                const Interval& right,
                                                                const Interval& pending,
                                                                const RefineParams& params) {
  if (params.mode == RefineMode::nearest) {
    const Interval span{left.start, right.end};
    return {frame_nearest_scores(features, left, pending, span, MotionSide::arriving, params),
            frame_nearest_scores(features, right, pending, span, MotionSide::leaving, params)};
  }
  return {frame_log_densities(fit_rows(features, left, params.gmm), features, pending),
          frame_log_densities(fit_rows(features, right, params.gmm), features, pending)};
}

}  // namespace

int refine_one(const Interval& pending, const PendingLikelihoods& likelihoods, RefineMode mode,
               int provisional) {
  if (pending.empty()) return provisional;
  switch (mode) {
    case RefineMode::halves: return refine_by_halves(pending, likelihoods);
    case RefineMode::likelihood:
    case RefineMode::nearest: return split_maximising_score(pending, likelihoods);
    case RefineMode::none: return provisional;
  }
  return provisional;
}

Interval refinement_neighbourhood(const Regions& regions, std::size_t k, int context) {
  return {training_rows(regions.confidence[k], true, context).start,
          training_rows(regions.confidence[k + 1], false, context).end};
}

std::vector<int> refine_boundaries(const TakeFeatures& features, const Regions& regions,
                                   const RefineParams& params) {
  std::vector<int> boundaries;
  for (std::size_t k = 0; k < regions.pending.size(); ++k) {
    const PendingRegion& pending = regions.pending[k];
    if (params.mode == RefineMode::none || pending.frames.empty()) {
      boundaries.push_back(pending.provisional);
      continue;
    }
    const Interval left = training_rows(regions.confidence[k], true, params.context);
    const Interval right = training_rows(regions.confidence[k + 1], false, params.context);
    PendingLikelihoods l;
    std::tie(l.angle_left, l.angle_right) =
        side_scores(features.angles, left, right, pending.frames, params);
    std::tie(l.distance_left, l.distance_right) =
        side_scores(features.distances, left, right, pending.frames, params);
    boundaries.push_back(refine_one(pending.frames, l, params.mode, pending.provisional));
  }
  return boundaries;
}

}  // namespace mocapseg
