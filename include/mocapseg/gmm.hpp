// Gaussian mixture model with full covariances: k-means++ initialisation, EM in log space.
// Used by refinement (paper section 4.2, eqs. 17-18) to model the frames of a confidence region.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

namespace mocapseg {

struct GmmParams {
  int components = 3;             ///< M, paper section 5: M = 3
  int max_iterations = 100;       ///< EM iterations at most
  double tolerance = 1e-6;        ///< stop when mean log-likelihood per sample improves less
  double covariance_floor = 1e-3; ///< added to every covariance diagonal, relative to the data's
                                  ///< per-dimension variance (keeps EM away from singularities)
  std::uint64_t seed = 1;         ///< k-means++ seed: same data and seed give the same model
};

class Gmm {
 public:
  /// Fits to the rows of `samples` (n x d). Fewer samples than components reduces the
  /// number of components. Throws std::invalid_argument on an empty or non-finite input.
  static Gmm fit(const Eigen::MatrixXd& samples, const GmmParams& params);

  /// log p(x) of one sample (a d-vector).
  [[nodiscard]] double log_density(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  /// Sum of log p(x_i) over the rows of `samples` (frames taken as independent, eq. 20).
  [[nodiscard]] double log_likelihood(const Eigen::Ref<const Eigen::MatrixXd>& samples) const;

  [[nodiscard]] int components() const { return static_cast<int>(weights_.size()); }
  [[nodiscard]] int dimension() const;
  [[nodiscard]] const std::vector<double>& weights() const { return weights_; }
  [[nodiscard]] const std::vector<Eigen::VectorXd>& means() const { return means_; }
  [[nodiscard]] const std::vector<Eigen::MatrixXd>& covariances() const { return covariances_; }
  [[nodiscard]] int iterations() const { return iterations_; }

 private:
  std::vector<double> weights_;
  std::vector<Eigen::VectorXd> means_;
  std::vector<Eigen::MatrixXd> covariances_;
  std::vector<Eigen::MatrixXd> cholesky_lower_;  // L with L L^T = covariance
  std::vector<double> log_normaliser_;           // log w_k - d/2 log 2pi - log|L_k|
  int iterations_ = 0;
};

}  // namespace mocapseg
