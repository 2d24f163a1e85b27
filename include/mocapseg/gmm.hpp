// Gaussian mixture model with full covariances: k-means++ initialisation, EM in log space.
// Used by refinement (paper section 4.2, eqs. 17-18) to model the frames of a confidence region.
#pragma once

#include <Eigen/Dense>
#include <cstddef>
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
  /// A component whose responsibility mass falls below 1e-6 samples is re-seeded (never
  /// dropped): mean at the sample with the worst log-density, covariance the data's diagonal
  /// variance plus floor, weight 1/n. The returned parameters are the best of the trace.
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
  /// Mean log-likelihood per training sample: [0] for the k-means initialisation, [i] after
  /// EM iteration i (so size() == iterations() + 1).
  [[nodiscard]] const std::vector<double>& log_likelihood_trace() const {
    return log_likelihood_trace_;
  }

 private:
  std::vector<double> weights_;
  std::vector<Eigen::VectorXd> means_;
  std::vector<Eigen::MatrixXd> covariances_;
  std::vector<Eigen::MatrixXd> cholesky_lower_;  // L with L L^T = covariance
  std::vector<double> log_normaliser_;           // log w_k - d/2 log 2pi - log|L_k|
  int iterations_ = 0;
  std::vector<double> log_likelihood_trace_;

  struct Workspace;  // fit-time buffers, defined in gmm.cpp

  // log w_k + log N(x_i | k) of each row into out (rows x M); work is a d x (>= rows) buffer.
  void log_joint_block(const Eigen::Ref<const Eigen::MatrixXd>& rows, Eigen::MatrixXd& work,
                       Eigen::Ref<Eigen::MatrixXd> out) const;
  // E step: responsibilities and per-sample log-density into ws; returns the mean log-likelihood.
  double expect(const Eigen::MatrixXd& samples, Workspace& ws) const;
  // M step from responsibilities resp (n x M); `score` ranks samples for re-seeding (lowest =
  // worst explained). Returns true when a starved component was re-seeded.
  bool maximise(const Eigen::MatrixXd& samples, const Eigen::MatrixXd& resp,
                const Eigen::VectorXd& score, Workspace& ws);
  // Cholesky factor and log normaliser of component k (adds jitter only if LLT fails).
  void factorise(std::size_t k, const Eigen::VectorXd& variance);
};

}  // namespace mocapseg
