#include "mocapseg/divergence.hpp"

#include <algorithm>
#include <stdexcept>

namespace mocapseg {

namespace {

double window_divergence(const SlidingMoments<kFeatureDims>& before,
                         const SlidingMoments<kFeatureDims>& after, const DivergenceParams& params) {
  const Vector12 mean_before = before.mean(), mean_after = after.mean();
  const Matrix12 cov_before = before.covariance(), cov_after = after.covariance();
  // Pooled diagonal: both windows' variances plus the spread of their means. A floor relative
  // to its own mean keeps a dimension that never moves from dividing by zero.
  const Vector12 gap = mean_after - mean_before;
  Vector12 pooled = 0.5 * (cov_before.diagonal() + cov_after.diagonal()) +
                    0.25 * gap.cwiseProduct(gap);
  pooled = pooled.cwiseMax(1e-9 * std::max(pooled.mean(), 1e-300));
  const double keep = 1.0 - params.shrinkage;
  const Vector12 var_before = keep * cov_before.diagonal() + params.shrinkage * pooled;
  const Vector12 var_after = keep * cov_after.diagonal() + params.shrinkage * pooled;
  const Vector12 ratio = var_before.cwiseQuotient(var_after);
  const Vector12 precision_sum = var_before.cwiseInverse() + var_after.cwiseInverse();
  const Vector12 kl = 0.5 * (ratio + ratio.cwiseInverse() - Vector12::Constant(2.0) +
                             gap.cwiseProduct(gap).cwiseProduct(precision_sum));
  return kl.mean();
}

const DivergenceParams& checked(const DivergenceParams& params) {
  if (params.window < 2) throw std::invalid_argument("divergence: window below 2 frames");
  return params;
}

}  // namespace

void DivergenceDetector::Windows::push(const FeatureRow& row) {
  // The frame leaving the window after enters the window before: they stay adjacent.
  if (after.full()) before.push(after.rows().front());
  after.push(row);
}

DivergenceDetector::DivergenceDetector(const DivergenceParams& params)
    : params_(checked(params)),
      angles_(static_cast<std::size_t>(params.window)),
      distances_(static_cast<std::size_t>(params.window)) {}

std::optional<FrameScore> DivergenceDetector::push(const FeatureRow& angles,
                                                   const FeatureRow& distances) {
  angles_.push(angles);
  distances_.push(distances);
  ++frames_;
  if (!angles_.before.full()) return std::nullopt;
  return FrameScore{frames_ - params_.window,
                    0.5 * (window_divergence(angles_.before, angles_.after, params_) +
                           window_divergence(distances_.before, distances_.after, params_))};
}

Eigen::VectorXd divergence_score(const TakeFeatures& features, const DivergenceParams& params) {
  DivergenceDetector detector(params);
  return detector_curve(detector, features, 1);
}

}  // namespace mocapseg
