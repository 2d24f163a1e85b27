// Gaussian mixture: k-means++ seeding, Lloyd refinement, then EM with log-space responsibilities.
#include "mocapseg/gmm.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

namespace mocapseg {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr int kLloydIterations = 10;     // k-means only seeds EM: a rough partition suffices
constexpr Index kBlockRows = 256;        // rows per triangular solve: d x 256 stays in cache
constexpr double kMinimumVariance = 1e-12;  // stands in for a constant dimension's variance
constexpr double kStarvedMass = 1e-6;    // responsibility (in samples) below which we re-seed
constexpr double kJitterScale = 1e-10;   // first LLT rescue, relative to the data variance
constexpr int kJitterAttempts = 8;       // each attempt multiplies the jitter by 100

// Uniform double in [0, 1) from the top 53 bits: portable, unlike uniform_real_distribution.
double unit_draw(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

template <typename Row>
double log_sum_exp(const Eigen::MatrixBase<Row>& values) {
  const double top = values.maxCoeff();
  if (!std::isfinite(top)) return top;  // all -inf: the sum is -inf, and avoids inf - inf
  return top + std::log((values.array() - top).exp().sum());
}

void validate(const MatrixXd& samples, const GmmParams& params) {
  if (samples.rows() == 0 || samples.cols() == 0)
    throw std::invalid_argument("Gmm::fit: empty sample matrix (" +
                                std::to_string(samples.rows()) + " x " +
                                std::to_string(samples.cols()) + ")");
  if (!samples.allFinite())
    throw std::invalid_argument("Gmm::fit: samples contain NaN or infinite values");
  if (params.components < 1)
    throw std::invalid_argument("Gmm::fit: components must be at least 1");
  if (params.max_iterations < 0)
    throw std::invalid_argument("Gmm::fit: max_iterations must not be negative");
  if (!std::isfinite(params.tolerance))
    throw std::invalid_argument("Gmm::fit: tolerance must be finite");
  if (!std::isfinite(params.covariance_floor) || params.covariance_floor < 0.0)
    throw std::invalid_argument("Gmm::fit: covariance_floor must be finite and >= 0");
}

// Per-dimension variance of all samples, clamped so a constant dimension still gets a floor.
VectorXd clamped_variance(const MatrixXd& samples) {
  const VectorXd mean = samples.colwise().mean().transpose();
  const VectorXd variance =
      (samples.rowwise() - mean.transpose()).colwise().squaredNorm().transpose() /
      static_cast<double>(samples.rows());
  return variance.cwiseMax(kMinimumVariance);
}

VectorXd squared_distances(const MatrixXd& samples, Index row) {
  return (samples.rowwise() - samples.row(row)).rowwise().squaredNorm();
}

// First index whose running sum of weights exceeds target; rounding can leave target at the
// total, so fall back to the last index with positive weight.
Index weighted_index(const VectorXd& weights, double target) {
  double running = 0.0;
  Index last_positive = 0;
  for (Index i = 0; i < weights.size(); ++i) {
    running += weights[i];
    if (weights[i] > 0.0) last_positive = i;
    if (running > target) return i;
  }
  return last_positive;
}

// k-means++ seeds (rows of the result). Stops early when every sample coincides with a seed,
// which is how "fewer distinct samples than components" reduces the component count.
MatrixXd kmeanspp_seeds(const MatrixXd& samples, int wanted, std::mt19937_64& rng) {
  const Index n = samples.rows();
  const Index first = std::min(n - 1, static_cast<Index>(unit_draw(rng) * static_cast<double>(n)));
  std::vector<Index> chosen{first};
  VectorXd nearest = squared_distances(samples, first);
  while (static_cast<int>(chosen.size()) < wanted) {
    const double total = nearest.sum();
    if (!(total > 0.0)) break;
    const Index next = weighted_index(nearest, unit_draw(rng) * total);
    chosen.push_back(next);
    nearest = nearest.cwiseMin(squared_distances(samples, next));
  }
  MatrixXd seeds(static_cast<Index>(chosen.size()), samples.cols());
  for (std::size_t c = 0; c < chosen.size(); ++c)
    seeds.row(static_cast<Index>(c)) = samples.row(chosen[c]);
  return seeds;
}

// Nearest centre of every sample (ties to the lower index); distance2 gets the squared distance.
std::vector<Index> assign_nearest(const MatrixXd& samples, const MatrixXd& centres,
                                  VectorXd& distance2) {
  std::vector<Index> labels(static_cast<std::size_t>(samples.rows()), 0);
  distance2.resize(samples.rows());
  for (Index i = 0; i < samples.rows(); ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (Index c = 0; c < centres.rows(); ++c) {
      const double d2 = (samples.row(i) - centres.row(c)).squaredNorm();
      if (d2 < best) {
        best = d2;
        labels[static_cast<std::size_t>(i)] = c;
      }
    }
    distance2[i] = best;
  }
  return labels;
}

// Centres become the means of their samples; an empty cluster keeps its centre (EM's
// starvation rule deals with it later).
void update_centres(const MatrixXd& samples, const std::vector<Index>& labels, MatrixXd& centres) {
  MatrixXd sums = MatrixXd::Zero(centres.rows(), centres.cols());
  VectorXd counts = VectorXd::Zero(centres.rows());
  for (Index i = 0; i < samples.rows(); ++i) {
    const Index c = labels[static_cast<std::size_t>(i)];
    sums.row(c) += samples.row(i);
    counts[c] += 1.0;
  }
  for (Index c = 0; c < centres.rows(); ++c)
    if (counts[c] > 0.0) centres.row(c) = sums.row(c) / counts[c];
}

// Lloyd iterations from the seeds; returns the one-hot responsibilities of the final labels.
MatrixXd lloyd(const MatrixXd& samples, MatrixXd centres, VectorXd& distance2) {
  std::vector<Index> labels = assign_nearest(samples, centres, distance2);
  for (int iteration = 0; iteration < kLloydIterations; ++iteration) {
    update_centres(samples, labels, centres);
    std::vector<Index> next = assign_nearest(samples, centres, distance2);
    const bool settled = next == labels;
    labels = std::move(next);
    if (settled) break;
  }
  MatrixXd hard = MatrixXd::Zero(samples.rows(), centres.rows());
  for (Index i = 0; i < samples.rows(); ++i) hard(i, labels[static_cast<std::size_t>(i)]) = 1.0;
  return hard;
}

// Index of the lowest score, marked +inf so the next starved component picks another sample.
Index take_worst(VectorXd& score) {
  Index worst = 0;
  for (Index i = 1; i < score.size(); ++i)
    if (score[i] < score[worst]) worst = i;
  score[worst] = std::numeric_limits<double>::infinity();
  return worst;
}

}  // namespace

struct Gmm::Workspace {
  VectorXd variance;     // clamped per-dimension data variance
  VectorXd floor;        // covariance_floor * variance, added to every covariance diagonal
  MatrixXd resp;         // n x M: log joint, then responsibilities
  VectorXd log_density;  // n: log p(x_i) under the current parameters
  MatrixXd centered;     // n x d: responsibility-weighted centred samples
  MatrixXd work;         // d x kBlockRows: triangular-solve buffer
};

int Gmm::dimension() const { return means_.empty() ? 0 : static_cast<int>(means_.front().size()); }

void Gmm::log_joint_block(const Eigen::Ref<const MatrixXd>& rows, MatrixXd& work,
                          Eigen::Ref<MatrixXd> out) const {
  auto z = work.leftCols(rows.rows());
  for (std::size_t k = 0; k < weights_.size(); ++k) {
    z = rows.transpose();
    z.colwise() -= means_[k];
    cholesky_lower_[k].triangularView<Eigen::Lower>().solveInPlace(z);  // z = L^-1 (x - mu)
    out.col(static_cast<Index>(k)).array() =
        log_normaliser_[k] - 0.5 * z.colwise().squaredNorm().transpose().array();
  }
}

// Allocates two tiny buffers per call: callers with many samples should use log_likelihood.
double Gmm::log_density(const Eigen::Ref<const VectorXd>& x) const {
  if (components() == 0 || x.size() != dimension())
    throw std::invalid_argument("Gmm::log_density: sample size does not match the model");
  MatrixXd work(x.size(), 1);
  MatrixXd joint(1, components());
  log_joint_block(x.transpose(), work, joint);
  return log_sum_exp(joint.row(0));
}

double Gmm::log_likelihood(const Eigen::Ref<const MatrixXd>& samples) const {
  const Index n = samples.rows();
  if (n == 0) return 0.0;
  if (components() == 0 || samples.cols() != dimension())
    throw std::invalid_argument("Gmm::log_likelihood: sample width does not match the model");
  // Buffers are sized once per call; the rows are processed in blocks through them.
  const Index block = std::min(n, kBlockRows);
  MatrixXd work(samples.cols(), block);
  MatrixXd joint(block, components());
  double total = 0.0;
  for (Index start = 0; start < n; start += block) {
    const Index rows = std::min(block, n - start);
    log_joint_block(samples.middleRows(start, rows), work, joint.topRows(rows));
    for (Index i = 0; i < rows; ++i) total += log_sum_exp(joint.row(i));
  }
  return total;
}

double Gmm::expect(const MatrixXd& samples, Workspace& ws) const {
  const Index n = samples.rows();
  for (Index start = 0; start < n; start += kBlockRows) {
    const Index rows = std::min(kBlockRows, n - start);
    log_joint_block(samples.middleRows(start, rows), ws.work, ws.resp.middleRows(start, rows));
  }
  double total = 0.0;
  for (Index i = 0; i < n; ++i) {
    const double log_p = log_sum_exp(ws.resp.row(i));
    ws.log_density[i] = log_p;
    total += log_p;
    if (std::isfinite(log_p))
      ws.resp.row(i) = (ws.resp.row(i).array() - log_p).exp().matrix();
    else  // only on overflowing distances: share the sample rather than produce NaN
      ws.resp.row(i).setConstant(1.0 / static_cast<double>(ws.resp.cols()));
  }
  return total / static_cast<double>(n);
}

bool Gmm::maximise(const MatrixXd& samples, const MatrixXd& resp, const VectorXd& score,
                   Workspace& ws) {
  const Index n = samples.rows();
  const auto count = static_cast<std::size_t>(resp.cols());
  weights_.resize(count);
  means_.resize(count);
  covariances_.resize(count);
  cholesky_lower_.resize(count);
  log_normaliser_.resize(count);
  VectorXd remaining;  // copy of score, made only when a re-seed needs it
  bool reseeded = false;
  for (std::size_t k = 0; k < count; ++k) {
    const auto col = resp.col(static_cast<Index>(k));
    const double mass = col.sum();
    if (mass < kStarvedMass) {
      // Keep M components: restart k on the worst-explained sample with a broad covariance.
      if (!reseeded) remaining = score;
      reseeded = true;
      means_[k] = samples.row(take_worst(remaining)).transpose();
      covariances_[k] = (ws.variance + ws.floor).asDiagonal();
      weights_[k] = 1.0 / static_cast<double>(n);
      continue;
    }
    weights_[k] = mass / static_cast<double>(n);
    means_[k] = samples.transpose() * col / mass;
    // Centre before the outer product: mocap coordinates have offsets far above their spread.
    ws.centered = ((samples.rowwise() - means_[k].transpose()).array().colwise() *
                   col.array().sqrt()).matrix();
    MatrixXd& cov = covariances_[k];
    cov.setZero(samples.cols(), samples.cols());
    cov.selfadjointView<Eigen::Lower>().rankUpdate(ws.centered.transpose(), 1.0 / mass);
    cov.triangularView<Eigen::StrictlyUpper>() = cov.transpose().eval();
    cov.diagonal() += ws.floor;
  }
  double weight_sum = 0.0;
  for (double w : weights_) weight_sum += w;
  for (double& w : weights_) w /= weight_sum;  // re-seeded weights break the sum to one
  for (std::size_t k = 0; k < count; ++k) factorise(k, ws.variance);
  return reseeded;
}

void Gmm::factorise(std::size_t k, const VectorXd& variance) {
  MatrixXd& cov = covariances_[k];
  Eigen::LLT<MatrixXd> llt(cov);
  // With a positive floor LLT cannot fail in exact arithmetic; rounding (or a zero floor on
  // degenerate data) can, so add growing jitter rather than abort the fit.
  double jitter = kJitterScale;
  for (int attempt = 0; llt.info() != Eigen::Success; ++attempt, jitter *= 100.0) {
    if (attempt == kJitterAttempts)
      throw std::runtime_error("Gmm: covariance is not positive definite even with jitter");
    cov.diagonal() += jitter * variance;
    llt.compute(cov);
  }
  cholesky_lower_[k] = llt.matrixL();
  const double dim = static_cast<double>(cov.rows());
  log_normaliser_[k] = std::log(weights_[k]) - 0.5 * dim * std::log(2.0 * std::numbers::pi) -
                       cholesky_lower_[k].diagonal().array().log().sum();
}

Gmm Gmm::fit(const MatrixXd& samples, const GmmParams& params) {
  validate(samples, params);
  Workspace ws;
  ws.variance = clamped_variance(samples);
  ws.floor = params.covariance_floor * ws.variance;

  std::mt19937_64 rng(params.seed);
  VectorXd distance2;
  const MatrixXd hard = lloyd(samples, kmeanspp_seeds(samples, params.components, rng), distance2);

  ws.resp.resize(samples.rows(), hard.cols());
  ws.log_density.resize(samples.rows());
  ws.centered.resize(samples.rows(), samples.cols());
  ws.work.resize(samples.cols(), kBlockRows);

  Gmm model;
  model.maximise(samples, hard, -distance2, ws);  // farthest from its centre = worst explained
  double previous = model.expect(samples, ws);
  model.log_likelihood_trace_.push_back(previous);
  Gmm best = model;
  for (int iteration = 1; iteration <= params.max_iterations; ++iteration) {
    const bool reseeded = model.maximise(samples, ws.resp, ws.log_density, ws);
    const double current = model.expect(samples, ws);
    model.iterations_ = iteration;
    model.log_likelihood_trace_.push_back(current);
    if (current > best.log_likelihood_trace_.back()) best = model;
    // A re-seed is a restart, not an EM step: its change in likelihood says nothing about
    // convergence. Written as !(>=) so a NaN likelihood also stops.
    if (!reseeded && !(current - previous >= params.tolerance)) break;
    previous = current;
  }
  // EM can dip (after a re-seed, or through the floor): return the best parameters seen,
  // but with the full trace and iteration count.
  if (best.log_likelihood_trace_.back() > model.log_likelihood_trace_.back()) {
    best.iterations_ = model.iterations_;
    best.log_likelihood_trace_ = std::move(model.log_likelihood_trace_);
    return best;
  }
  return model;
}

}  // namespace mocapseg
