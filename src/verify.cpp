#include "mocapseg/verify.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "mocapseg/refine.hpp"

namespace mocapseg {

namespace {

/// Every `step`th row of `rows`, from its first.
Eigen::MatrixXd every_nth_row(const FeatureMatrix& features, const Interval& rows, int step) {
  const int count = (rows.length() + step - 1) / step;
  Eigen::MatrixXd samples(count, features.cols());
  for (int i = 0; i < count; ++i) samples.row(i) = features.row(rows.start + i * step);
  return samples;
}

double mean_log_density(const Gmm& model, const Eigen::MatrixXd& samples) {
  return model.log_likelihood(samples) / static_cast<double>(samples.rows());
}

double set_divergence(const FeatureMatrix& features, const Interval& left, const Interval& right,
                      const GmmParams& gmm, int sample_step) {
  const Eigen::MatrixXd left_samples = every_nth_row(features, left, sample_step);
  const Eigen::MatrixXd right_samples = every_nth_row(features, right, sample_step);
  const Gmm left_model = Gmm::fit(left_samples, gmm);
  const Gmm right_model = Gmm::fit(right_samples, gmm);
  return mean_log_density(right_model, right_samples) -
         mean_log_density(left_model, right_samples) +
         mean_log_density(left_model, left_samples) -
         mean_log_density(right_model, left_samples);
}

/// The merge's GMMs: refinement's settings with the merge's own covariance floor.
GmmParams merge_gmm(const GmmParams& gmm, const VerifyParams& params) {
  GmmParams merge = gmm;
  merge.covariance_floor = params.covariance_floor;
  return merge;
}

}  // namespace

double segment_divergence(const TakeFeatures& features, const Interval& left,
                          const Interval& right, const GmmParams& gmm, int sample_step) {
  if (sample_step < 1)
    throw std::invalid_argument("segment_divergence: sample_step must be at least 1, got " +
                                std::to_string(sample_step));
  return set_divergence(features.angles, left, right, gmm, sample_step) +
         set_divergence(features.distances, left, right, gmm, sample_step);
}

std::vector<int> merge_similar_segments(const TakeFeatures& features, std::vector<int> boundaries,
                                        const VerifyParams& params, const GmmParams& gmm) {
  if (params.min_divergence <= 0) return boundaries;
  const int frames = features.frames();
  const GmmParams merge = merge_gmm(gmm, params);
  const auto divergence_at = [&](std::size_t k) {  // of the segments either side of boundary k
    const int start = k == 0 ? 0 : boundaries[k - 1];
    const int end = k + 1 == boundaries.size() ? frames - 1 : boundaries[k + 1] - 1;
    return segment_divergence(features, {start, boundaries[k] - 1}, {boundaries[k], end}, merge,
                              params.sample_step);
  };
  std::vector<double> divergence;
  for (std::size_t k = 0; k < boundaries.size(); ++k) divergence.push_back(divergence_at(k));
  while (!boundaries.empty()) {
    const auto weakest = std::min_element(divergence.begin(), divergence.end());
    if (*weakest >= params.min_divergence) break;
    const auto k = static_cast<std::size_t>(weakest - divergence.begin());
    boundaries.erase(boundaries.begin() + static_cast<std::ptrdiff_t>(k));
    divergence.erase(weakest);
    if (k > 0) divergence[k - 1] = divergence_at(k - 1);
    if (k < boundaries.size()) divergence[k] = divergence_at(k);
  }
  return boundaries;
}

std::vector<int> keep_distinct_neighbourhoods(const TakeFeatures& features,
                                             const Regions& regions,
                                             const std::vector<int>& refined, int context,
                                             const VerifyParams& params, const GmmParams& gmm) {
  if (refined.size() != regions.pending.size())
    throw std::invalid_argument("keep_distinct_neighbourhoods: " + std::to_string(refined.size()) +
                                " boundaries for " + std::to_string(regions.pending.size()) +
                                " pending regions");
  if (params.min_divergence <= 0) return refined;
  const GmmParams merge = merge_gmm(gmm, params);
  std::vector<int> kept;
  for (std::size_t k = 0; k < refined.size(); ++k) {
    const Interval span = refinement_neighbourhood(regions, k, context);
    const int b = refined[k];
    if (segment_divergence(features, {span.start, b - 1}, {b, span.end}, merge,
                           params.sample_step) >= params.min_divergence)
      kept.push_back(b);
  }
  return kept;
}

std::vector<int> keep_where_score_reaches(const Eigen::VectorXd& score,
                                          const std::vector<int>& boundaries, double threshold,
                                          int reach) {
  const auto frames = static_cast<int>(score.size());
  std::vector<int> kept;
  for (int b : boundaries) {
    const int first = std::clamp(b - reach, 0, frames), last = std::clamp(b + reach + 1, 0, frames);
    if (last > first && score.segment(first, last - first).maxCoeff() >= threshold)
      kept.push_back(b);
  }
  return kept;
}

}  // namespace mocapseg
