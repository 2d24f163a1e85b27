#include "mocapseg/divergence.hpp"

#include <algorithm>
#include <numeric>

namespace mocapseg {

namespace {

/// Prefix sums of rows and of their outer products, so any window's moments cost O(d^2).
/// Rows are shifted by the first row first: the sums then stay small and cancel less.
class PrefixMoments {
 public:
  explicit PrefixMoments(const FeatureMatrix& rows) : shift_(rows.row(0).transpose()) {
    const auto n = rows.rows();
    sum_.assign(static_cast<std::size_t>(n + 1), Vector12::Zero());
    outer_.assign(static_cast<std::size_t>(n + 1), Matrix12::Zero());
    for (Eigen::Index t = 0; t < n; ++t) {
      const Vector12 x = rows.row(t).transpose() - shift_;
      const auto k = static_cast<std::size_t>(t);
      sum_[k + 1] = sum_[k] + x;
      outer_[k + 1] = outer_[k] + x * x.transpose();
    }
  }

  /// Mean and population covariance of rows [first, first + count).
  void window(int first, int count, Vector12& mean, Matrix12& covariance) const {
    const auto a = static_cast<std::size_t>(first), b = static_cast<std::size_t>(first + count);
    const Vector12 centred_mean = (sum_[b] - sum_[a]) / count;
    covariance = (outer_[b] - outer_[a]) / count - centred_mean * centred_mean.transpose();
    mean = centred_mean + shift_;
  }

 private:
  Vector12 shift_;
  std::vector<Vector12> sum_;
  std::vector<Matrix12> outer_;
};

double window_divergence(const PrefixMoments& moments, int t, const DivergenceParams& params) {
  Vector12 mean_before, mean_after;
  Matrix12 cov_before, cov_after;
  moments.window(t - params.window, params.window, mean_before, cov_before);
  moments.window(t, params.window, mean_after, cov_after);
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

}  // namespace

Eigen::VectorXd divergence_score(const TakeFeatures& features, const DivergenceParams& params) {
  const int frames = features.frames();
  Eigen::VectorXd score = Eigen::VectorXd::Zero(frames);
  if (params.window < 2 || frames < 2 * params.window) return score;
  const PrefixMoments angles(features.angles), distances(features.distances);
  for (int t = params.window; t + params.window <= frames; ++t)
    score[t] = 0.5 * (window_divergence(angles, t, params) + window_divergence(distances, t, params));
  return score;
}

}  // namespace mocapseg
