#include "mocapseg/ccf.hpp"

#include <cmath>
#include <stdexcept>

namespace mocapseg {

namespace {

void fix_signs(Matrix12& eigenvectors, const PpcaModel* previous) {
  for (int i = 0; i < kFeatureDims; ++i) {
    auto column = eigenvectors.col(i);
    double reference = 0;
    if (previous != nullptr) {
      reference = column.dot(previous->eigenvectors.col(i));
    } else {
      Eigen::Index largest = 0;
      column.cwiseAbs().maxCoeff(&largest);
      reference = column[largest];
    }
    if (reference < 0) column = -column;
  }
}

}  // namespace

PpcaModel fit_ppca(const Vector12& mean, const Matrix12& covariance, const PpcaParams& params,
                   const PpcaModel* previous) {
  if (params.q < 1 || params.q >= kFeatureDims)
    throw std::invalid_argument("PPCA q must be in [1, 11], got " + std::to_string(params.q));
  const Eigen::SelfAdjointEigenSolver<Matrix12> solver(covariance);
  PpcaModel model;
  model.mean = mean;
  // Eigen sorts ascending; eq. (9) wants descending. Tiny negative round-off is clamped to 0.
  model.eigenvalues = solver.eigenvalues().reverse().cwiseMax(0.0);
  model.eigenvectors = solver.eigenvectors().rowwise().reverse();
  fix_signs(model.eigenvectors, previous);

  const int q = params.q;
  const int rest = kFeatureDims - q;
  model.noise = model.eigenvalues.tail(rest).sum() / rest;  // eq. (4)
  const double total = model.eigenvalues.sum();
  model.weights = total > 0 ? Vector12(model.eigenvalues / total) : Vector12::Zero();  // eq. (12)
  // Eq. (11): Z = sum_{i<=q} w_i h_i + eps/(12-q) sum_{i>q} w_i h_i, with h_i = G v_i.
  Vector12 coefficients = model.weights;
  coefficients.tail(rest) *= model.noise / rest;
  model.direction = model.eigenvectors * coefficients;
  return model;
}

PpcaModel fit_ppca(const FeatureMatrix& features, const PpcaParams& params) {
  if (features.rows() < 2) throw std::invalid_argument("PPCA needs at least 2 frames");
  const Vector12 mean = features.colwise().mean().transpose();
  const auto centred = features.rowwise() - mean.transpose();
  Matrix12 scatter = centred.transpose() * centred;  // eq. (8)
  if (params.scatter_over_frames) scatter /= static_cast<double>(features.rows());
  return fit_ppca(mean, scatter, params);
}

Eigen::VectorXd characteristic(const FeatureMatrix& features, const PpcaModel& model) {
  return (features.rowwise() - model.mean.transpose()) * model.direction;
}

Eigen::VectorXd gaussian_kernel(double sigma) {
  if (!(sigma > 0)) return Eigen::VectorXd::Ones(1);
  const int radius = static_cast<int>(std::ceil(3.0 * sigma));
  Eigen::VectorXd kernel(2 * radius + 1);
  for (int i = -radius; i <= radius; ++i)
    kernel[i + radius] = std::exp(-0.5 * (i * i) / (sigma * sigma));
  return kernel / kernel.sum();
}

Eigen::VectorXd gaussian_smooth(const Eigen::VectorXd& signal, double sigma) {
  const Eigen::VectorXd kernel = gaussian_kernel(sigma);
  const auto radius = (kernel.size() - 1) / 2;
  const auto n = signal.size();
  Eigen::VectorXd smoothed(n);
  for (Eigen::Index t = 0; t < n; ++t) {
    const Eigen::Index first = std::max<Eigen::Index>(0, t - radius);
    const Eigen::Index last = std::min<Eigen::Index>(n - 1, t + radius);
    const auto weights = kernel.segment(first - t + radius, last - first + 1);
    smoothed[t] = weights.dot(signal.segment(first, last - first + 1)) / weights.sum();
  }
  return smoothed;
}

Eigen::VectorXd normalise_to_180(const Eigen::VectorXd& signal) {
  if (signal.size() == 0) return signal;
  const double low = signal.minCoeff();
  const double range = signal.maxCoeff() - low;
  if (!(range > 0)) return Eigen::VectorXd::Zero(signal.size());
  return (signal.array() - low) * (180.0 / range);
}

Ccf compute_ccf(const FeatureMatrix& features, const CcfParams& params) {
  Ccf ccf;
  if (features.rows() < 2) {  // no spread to model: flat, as the stream's before its first model
    ccf.normalised = Eigen::VectorXd::Zero(features.rows());
    return ccf;
  }
  const PpcaModel model = fit_ppca(features, params.ppca);
  ccf.normalised = normalise_to_180(gaussian_smooth(characteristic(features, model), params.sigma));
  return ccf;
}

}  // namespace mocapseg
