// Tests of the Gaussian mixture: recovery, closed form, consistency, determinism, degeneracy.
#include "mocapseg/gmm.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using mocapseg::Gmm;
using mocapseg::GmmParams;

// Portable draws: the standard distributions are implementation-defined.
double unit_draw(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double normal_draw(std::mt19937_64& rng) {  // Box-Muller, one value per pair
  const double u1 = 1.0 - unit_draw(rng);   // (0, 1]: log stays finite
  const double u2 = unit_draw(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

struct Mixture {
  std::vector<double> weights;
  std::vector<VectorXd> means;
  std::vector<MatrixXd> covariances;
};

MatrixXd sample_mixture(const Mixture& mix, Index n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const Index d = mix.means.front().size();
  MatrixXd samples(n, d);
  VectorXd z(d);
  for (Index i = 0; i < n; ++i) {
    const double u = unit_draw(rng);
    std::size_t k = 0;
    for (double cumulative = mix.weights[0]; u >= cumulative && k + 1 < mix.weights.size();)
      cumulative += mix.weights[++k];
    for (Index j = 0; j < d; ++j) z[j] = normal_draw(rng);
    const MatrixXd lower = mix.covariances[k].llt().matrixL();
    samples.row(i) = (mix.means[k] + lower * z).transpose();
  }
  return samples;
}

Mixture well_separated_2d() {
  Mixture mix;
  mix.weights = {0.5, 0.3, 0.2};
  mix.means = {VectorXd::Zero(2), VectorXd(2), VectorXd(2)};
  mix.means[1] << 8.0, 0.0;
  mix.means[2] << 0.0, 8.0;
  MatrixXd c0(2, 2), c1(2, 2), c2(2, 2);
  c0 << 1.0, 0.3, 0.3, 0.5;
  c1 << 0.5, -0.2, -0.2, 1.0;
  c2 << 0.8, 0.0, 0.0, 0.8;
  mix.covariances = {c0, c1, c2};
  return mix;
}

// Overlapping 5-D components, so EM has real work to do after k-means.
Mixture overlapping_5d() {
  Mixture mix;
  mix.weights = {0.4, 0.35, 0.25};
  for (int k = 0; k < 3; ++k) {
    VectorXd mean = VectorXd::Zero(5);
    mean[k] = 2.0;
    MatrixXd cov = MatrixXd::Identity(5, 5) * (0.5 + 0.5 * k);
    cov(0, 1) = cov(1, 0) = 0.2;
    mix.means.push_back(mean);
    mix.covariances.push_back(cov);
  }
  return mix;
}

// Fitted component index for each true component, minimising the total mean distance.
std::array<std::size_t, 3> match_components(const Gmm& gmm, const Mixture& truth) {
  std::array<std::size_t, 3> perm{0, 1, 2};
  std::array<std::size_t, 3> best = perm;
  double best_cost = std::numeric_limits<double>::infinity();
  do {
    double cost = 0.0;
    for (std::size_t k = 0; k < 3; ++k) cost += (gmm.means()[perm[k]] - truth.means[k]).norm();
    if (cost < best_cost) {
      best_cost = cost;
      best = perm;
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

void expect_well_formed(const Gmm& gmm, const MatrixXd& samples) {
  ASSERT_GE(gmm.components(), 1);
  double weight_sum = 0.0;
  for (int k = 0; k < gmm.components(); ++k) {
    const auto sk = static_cast<std::size_t>(k);
    EXPECT_GT(gmm.weights()[sk], 0.0);
    weight_sum += gmm.weights()[sk];
    EXPECT_TRUE(gmm.means()[sk].allFinite());
    EXPECT_TRUE(gmm.covariances()[sk].allFinite());
    EXPECT_EQ(gmm.covariances()[sk].llt().info(), Eigen::Success);
  }
  EXPECT_NEAR(weight_sum, 1.0, 1e-12);
  for (Index i = 0; i < samples.rows(); ++i)
    EXPECT_TRUE(std::isfinite(gmm.log_density(samples.row(i).transpose()))) << "row " << i;
  EXPECT_TRUE(std::isfinite(gmm.log_likelihood(samples)));
}

TEST(Gmm, RecoversWellSeparatedMixture) {
  const Mixture truth = well_separated_2d();
  const MatrixXd samples = sample_mixture(truth, 3000, 42);
  const Gmm gmm = Gmm::fit(samples, GmmParams{});
  ASSERT_EQ(gmm.components(), 3);
  ASSERT_EQ(gmm.dimension(), 2);
  // Well separated: converges inside the budget, and stops on the tolerance rule.
  const GmmParams defaults;
  const std::vector<double>& trace = gmm.log_likelihood_trace();
  ASSERT_GE(gmm.iterations(), 1);
  ASSERT_LT(gmm.iterations(), defaults.max_iterations);
  ASSERT_EQ(trace.size(), static_cast<std::size_t>(gmm.iterations()) + 1);
  EXPECT_LT(trace.back() - trace[trace.size() - 2], defaults.tolerance);
  const auto match = match_components(gmm, truth);
  for (std::size_t k = 0; k < 3; ++k) {
    const std::size_t f = match[k];
    EXPECT_LT((gmm.means()[f] - truth.means[k]).norm(), 0.15) << "component " << k;
    EXPECT_NEAR(gmm.weights()[f], truth.weights[k], 0.05) << "component " << k;
    EXPECT_LT((gmm.covariances()[f] - truth.covariances[k]).cwiseAbs().maxCoeff(), 0.15)
        << "component " << k;
  }
}

TEST(Gmm, SingleComponentMatchesClosedFormGaussian) {
  const MatrixXd samples = sample_mixture(overlapping_5d(), 500, 7);
  GmmParams params;
  params.components = 1;
  params.covariance_floor = 1e-12;
  const Gmm gmm = Gmm::fit(samples, params);
  ASSERT_EQ(gmm.components(), 1);

  const VectorXd mean = samples.colwise().mean().transpose();
  const MatrixXd centered = samples.rowwise() - mean.transpose();
  const MatrixXd cov = centered.transpose() * centered / static_cast<double>(samples.rows());
  EXPECT_LT((gmm.means()[0] - mean).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT((gmm.covariances()[0] - cov).cwiseAbs().maxCoeff(), 1e-9);

  // Independent route: LU for the determinant and the quadratic form.
  const Eigen::FullPivLU<MatrixXd> lu(cov);
  const double log_det = std::log(lu.determinant());
  const double d = static_cast<double>(samples.cols());
  for (Index i = 0; i < 20; ++i) {
    const VectorXd shift = VectorXd::Constant(samples.cols(), 0.1 * static_cast<double>(i));
    const VectorXd x = samples.row(i).transpose() + shift;  // also probe away from the data
    const VectorXd diff = x - mean;
    const double quad = diff.dot(lu.solve(diff));
    const double expected = -0.5 * (d * std::log(2.0 * std::numbers::pi) + log_det + quad);
    EXPECT_NEAR(gmm.log_density(x), expected, 1e-8) << "point " << i;
  }
}

TEST(Gmm, LogLikelihoodIsSumOfLogDensities) {
  // 777 rows: several 256-row blocks plus a partial one.
  const MatrixXd samples = sample_mixture(overlapping_5d(), 777, 11);
  const Gmm gmm = Gmm::fit(samples, GmmParams{});
  const MatrixXd probe = sample_mixture(overlapping_5d(), 777, 12) * 1.5;
  double sum = 0.0;
  for (Index i = 0; i < probe.rows(); ++i) sum += gmm.log_density(probe.row(i).transpose());
  const double total = gmm.log_likelihood(probe);
  EXPECT_NEAR(total, sum, 1e-10 * std::abs(sum));
  EXPECT_NEAR(gmm.log_likelihood(probe.topRows(1)), gmm.log_density(probe.row(0).transpose()),
              1e-12);
  EXPECT_EQ(gmm.log_likelihood(MatrixXd(0, 5)), 0.0);
  EXPECT_THROW((void)gmm.log_likelihood(MatrixXd::Zero(3, 4)), std::invalid_argument);
  EXPECT_THROW((void)gmm.log_density(VectorXd::Zero(4)), std::invalid_argument);
}

TEST(Gmm, SameSeedGivesBitIdenticalModel) {
  const MatrixXd samples = sample_mixture(overlapping_5d(), 1000, 3);
  GmmParams params;
  params.seed = 12345;
  const Gmm a = Gmm::fit(samples, params);
  const Gmm b = Gmm::fit(samples, params);
  ASSERT_EQ(a.components(), b.components());
  EXPECT_EQ(a.iterations(), b.iterations());
  EXPECT_EQ(a.weights(), b.weights());
  EXPECT_EQ(a.log_likelihood_trace(), b.log_likelihood_trace());
  for (std::size_t k = 0; k < a.weights().size(); ++k) {
    EXPECT_TRUE(a.means()[k] == b.means()[k]) << "component " << k;
    EXPECT_TRUE(a.covariances()[k] == b.covariances()[k]) << "component " << k;
  }
  EXPECT_EQ(a.log_likelihood(samples), b.log_likelihood(samples));
}

TEST(Gmm, EmImprovesOnKMeansAndNeverDecreases) {
  const MatrixXd samples = sample_mixture(overlapping_5d(), 1000, 5);
  GmmParams params;
  params.tolerance = 1e-9;
  const Gmm gmm = Gmm::fit(samples, params);
  const std::vector<double>& trace = gmm.log_likelihood_trace();
  ASSERT_EQ(trace.size(), static_cast<std::size_t>(gmm.iterations()) + 1);
  ASSERT_GE(trace.size(), 3u);  // overlapping components: EM must iterate
  for (std::size_t i = 1; i < trace.size(); ++i)
    EXPECT_GE(trace[i], trace[i - 1] - 1e-9) << "EM iteration " << i;
  const double final_mean = gmm.log_likelihood(samples) / static_cast<double>(samples.rows());
  EXPECT_GT(final_mean, trace.front() + 1e-3);  // soft EM beats the hard k-means model
  EXPECT_NEAR(final_mean, *std::max_element(trace.begin(), trace.end()), 1e-10);
}

TEST(Gmm, ConstantDimensionStaysFinite) {
  MatrixXd samples = sample_mixture(well_separated_2d(), 600, 9);
  MatrixXd with_constant(samples.rows(), 3);
  with_constant << samples, MatrixXd::Constant(samples.rows(), 1, 1234.5);
  const Gmm gmm = Gmm::fit(with_constant, GmmParams{});
  EXPECT_EQ(gmm.components(), 3);
  expect_well_formed(gmm, with_constant);
  VectorXd off_plane = with_constant.row(0).transpose();
  off_plane[2] += 1.0;  // tiny floored variance: very unlikely, but still a finite number
  EXPECT_TRUE(std::isfinite(gmm.log_density(off_plane)));
  EXPECT_LT(gmm.log_density(off_plane), gmm.log_density(with_constant.row(0).transpose()));
}

TEST(Gmm, DuplicatedSamplesStayFinite) {
  MatrixXd samples(90, 2);
  for (Index i = 0; i < samples.rows(); ++i)
    samples.row(i) << static_cast<double>(i % 3), static_cast<double>((i % 3) * (i % 3));
  const Gmm gmm = Gmm::fit(samples, GmmParams{});
  ASSERT_EQ(gmm.components(), 3);
  expect_well_formed(gmm, samples);
  for (double w : gmm.weights()) EXPECT_NEAR(w, 1.0 / 3.0, 1e-9);
}

TEST(Gmm, FewerDistinctSamplesThanComponentsReducesCount) {
  MatrixXd two_distinct(10, 3);
  for (Index i = 0; i < two_distinct.rows(); ++i)
    two_distinct.row(i).setConstant(i < 4 ? 1.0 : -2.0);
  const Gmm two = Gmm::fit(two_distinct, GmmParams{});
  EXPECT_EQ(two.components(), 2);
  expect_well_formed(two, two_distinct);

  const MatrixXd identical = MatrixXd::Constant(7, 4, 3.25);
  const Gmm one = Gmm::fit(identical, GmmParams{});
  EXPECT_EQ(one.components(), 1);
  expect_well_formed(one, identical);

  const MatrixXd single = MatrixXd::Ones(1, 3);
  const Gmm lone = Gmm::fit(single, GmmParams{});
  EXPECT_EQ(lone.components(), 1);
  EXPECT_EQ(lone.dimension(), 3);
  expect_well_formed(lone, single);
}

TEST(Gmm, InvalidInputThrows) {
  EXPECT_THROW((void)Gmm::fit(MatrixXd(0, 0), GmmParams{}), std::invalid_argument);
  EXPECT_THROW((void)Gmm::fit(MatrixXd(0, 3), GmmParams{}), std::invalid_argument);
  EXPECT_THROW((void)Gmm::fit(MatrixXd(4, 0), GmmParams{}), std::invalid_argument);
  MatrixXd bad = MatrixXd::Ones(5, 2);
  bad(3, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)Gmm::fit(bad, GmmParams{}), std::invalid_argument);
  bad(3, 1) = std::numeric_limits<double>::infinity();
  EXPECT_THROW((void)Gmm::fit(bad, GmmParams{}), std::invalid_argument);
  GmmParams no_components;
  no_components.components = 0;
  EXPECT_THROW((void)Gmm::fit(MatrixXd::Ones(5, 2), no_components), std::invalid_argument);
}

}  // namespace
