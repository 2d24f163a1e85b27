#include "mocapseg/refine.hpp"

#include <algorithm>
#include <stdexcept>

namespace mocapseg {

RefineMode parse_refine_mode(const std::string& name) {
  if (name == "halves") return RefineMode::halves;
  if (name == "likelihood") return RefineMode::likelihood;
  if (name == "none") return RefineMode::none;
  throw std::invalid_argument("unknown refine mode '" + name + "' (halves, likelihood, none)");
}

std::string to_string(RefineMode mode) {
  switch (mode) {
    case RefineMode::halves: return "halves";
    case RefineMode::likelihood: return "likelihood";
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

int refine_by_likelihood(const Interval& pending, const PendingLikelihoods& l) {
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

/// Rows of the confidence region that train its GMM: the `context` frames nearest `toward`.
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

}  // namespace

int refine_one(const Interval& pending, const PendingLikelihoods& likelihoods, RefineMode mode,
               int provisional) {
  if (pending.empty()) return provisional;
  switch (mode) {
    case RefineMode::halves: return refine_by_halves(pending, likelihoods);
    case RefineMode::likelihood: return refine_by_likelihood(pending, likelihoods);
    case RefineMode::none: return provisional;
  }
  return provisional;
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
    l.angle_left = frame_log_densities(fit_rows(features.angles, left, params.gmm),
                                       features.angles, pending.frames);
    l.angle_right = frame_log_densities(fit_rows(features.angles, right, params.gmm),
                                        features.angles, pending.frames);
    l.distance_left = frame_log_densities(fit_rows(features.distances, left, params.gmm),
                                          features.distances, pending.frames);
    l.distance_right = frame_log_densities(fit_rows(features.distances, right, params.gmm),
                                           features.distances, pending.frames);
    boundaries.push_back(refine_one(pending.frames, l, params.mode, pending.provisional));
  }
  return boundaries;
}

}  // namespace mocapseg
