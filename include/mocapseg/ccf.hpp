// The comprehensive characteristic function (CCF) of one feature set, paper section 3:
// PPCA (eqs. 4-12), Gaussian smoothing (eq. 13), normalisation to [0, 180] (eq. 14).
#pragma once

#include <Eigen/Dense>

#include "mocapseg/features.hpp"

namespace mocapseg {

struct PpcaParams {
  int q = 3;  ///< principal directions kept (paper section 5: q = 3)
  /// Eq. (8) prints C = A^T A without 1/m. Decision (METHOD.md open point): divide by m, so the
  /// noise term eps of eq. (11) is a variance whose weight does not grow with the take's length
  /// (a sliding window and the whole take then give the same CCF shape). docs/open-points.md
  /// measures the literal reading.
  bool scatter_over_frames = true;
};

/// A fitted PPCA model. Eq. (11) is linear in the centred features, so the whole CCF is one
/// projection: Z_t = direction . (t_t - mean).
struct PpcaModel {
  Vector12 mean = Vector12::Zero();
  Vector12 eigenvalues = Vector12::Zero();   ///< descending, lambda_1 >= ... >= lambda_12
  Matrix12 eigenvectors = Matrix12::Identity();  ///< columns v_i, signs fixed (see fit_ppca)
  double noise = 0;                          ///< eps of eq. (4)
  Vector12 weights = Vector12::Zero();       ///< w_i of eq. (12)
  Vector12 direction = Vector12::Zero();     ///< sum_i c_i v_i with the coefficients of eq. (11)

  [[nodiscard]] double project(const FeatureRow& features) const {
    return direction.dot(features.transpose() - mean);
  }
};

/// Sign convention (METHOD.md open point): each eigenvector is flipped so that its component of
/// largest magnitude is positive; deterministic for a given covariance. `previous`, when given,
/// overrides it: each eigenvector then keeps the sign closest to the previous solve's (streaming).
[[nodiscard]] PpcaModel fit_ppca(const Vector12& mean, const Matrix12& covariance,
                                 const PpcaParams& params, const PpcaModel* previous = nullptr);
/// Fits from a take's rows: mean, covariance (see PpcaParams::scatter_over_frames), eigensolve.
[[nodiscard]] PpcaModel fit_ppca(const FeatureMatrix& features, const PpcaParams& params);

/// Z of eq. (11) for every frame.
[[nodiscard]] Eigen::VectorXd characteristic(const FeatureMatrix& features, const PpcaModel& model);

/// Weights of a Gaussian low-pass kernel of standard deviation sigma, truncated at 3 sigma
/// (radius = ceil(3 sigma)) and summing to 1.
[[nodiscard]] Eigen::VectorXd gaussian_kernel(double sigma);

/// Eq. (13). Near the ends the truncated kernel is renormalised over the frames that exist, so
/// the streaming filter (which sees no frame past the end either) gives the same values.
[[nodiscard]] Eigen::VectorXd gaussian_smooth(const Eigen::VectorXd& signal, double sigma);

/// Eq. (14): 180 (Z - min) / (max - min); a constant signal maps to 0.
[[nodiscard]] Eigen::VectorXd normalise_to_180(const Eigen::VectorXd& signal);

struct CcfParams {
  PpcaParams ppca;
  double sigma = 7.0;  ///< eq. (13)'s mu_2, frames (paper section 5: 7)
  // The paper's detector as a stream (Method::paper, offline too): its PPCA and [0, 180] range
  // slide with the take. Method::paper_whole_take fits both to the whole take instead.
  int ppca_window = 600;   ///< W: frames of the sliding PPCA (5 s)
  int resolve_every = 30;  ///< its eigenvectors are re-solved every this many frames (0.25 s)
  /// Frames whose smoothed CCF sets eq. (14)'s [0, 180] range (40 s), so tval means "large
  /// against every behaviour of the last 40 s", close to the whole take's "every behaviour";
  /// a window of a few seconds would make the small level changes inside one behaviour look
  /// large (measured in README).
  int normalise_window = 4800;
};

/// The whole-take chain for one feature set (Method::paper_whole_take): PPCA fit, eq. (11), (13),
/// (14), each over the whole take. Fewer than two frames give a flat CCF (no model).
struct Ccf {
  Eigen::VectorXd normalised;  ///< Z*, in [0, 180]
};
[[nodiscard]] Ccf compute_ccf(const FeatureMatrix& features, const CcfParams& params);

}  // namespace mocapseg
