#include "mocapseg/ccf.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace mocapseg {
namespace {

FeatureMatrix random_features(int frames, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  FeatureMatrix features(frames, kFeatureDims);
  for (int t = 0; t < frames; ++t)
    for (int j = 0; j < kFeatureDims; ++j)
      features(t, j) = static_cast<double>(rng() >> 11) * 0x1.0p-53 * (j + 1) +
                       std::sin(0.01 * t * (j % 3 + 1));
  return features;
}

TEST(Ppca, MatchesDirectEigenDecomposition) {
  const FeatureMatrix features = random_features(500, 7);
  PpcaParams params;
  const PpcaModel model = fit_ppca(features, params);

  const Vector12 mean = features.colwise().mean().transpose();
  const Eigen::MatrixXd centred = features.rowwise() - mean.transpose();
  const Eigen::MatrixXd covariance = centred.transpose() * centred / 500.0;
  const Eigen::EigenSolver<Eigen::MatrixXd> direct(covariance);  // general solver: independent
  std::vector<double> eigenvalues;
  for (int i = 0; i < kFeatureDims; ++i) eigenvalues.push_back(direct.eigenvalues()[i].real());
  std::sort(eigenvalues.rbegin(), eigenvalues.rend());
  for (int i = 0; i < kFeatureDims; ++i)
    EXPECT_NEAR(model.eigenvalues[i], eigenvalues[static_cast<std::size_t>(i)], 1e-10);
  // Each eigenvector satisfies C v = lambda v and has unit length.
  for (int i = 0; i < kFeatureDims; ++i) {
    const Eigen::VectorXd v = model.eigenvectors.col(i);
    EXPECT_NEAR((covariance * v - model.eigenvalues[i] * v).norm(), 0.0, 1e-10);
    EXPECT_NEAR(v.norm(), 1.0, 1e-12);
  }
  // Eq. (4): eps is the mean of the 12 - q smallest eigenvalues.
  double tail = 0;
  for (int i = 3; i < kFeatureDims; ++i) tail += eigenvalues[static_cast<std::size_t>(i)];
  EXPECT_NEAR(model.noise, tail / 9.0, 1e-10);
  EXPECT_NEAR(model.weights.sum(), 1.0, 1e-12);
}

TEST(Ppca, ProjectionIsEquationEleven) {
  const FeatureMatrix features = random_features(300, 3);
  const PpcaModel model = fit_ppca(features, PpcaParams{});
  const Eigen::VectorXd z = characteristic(features, model);
  for (int t : {0, 150, 299}) {
    const Vector12 g = features.row(t).transpose() - model.mean;
    const Vector12 h = model.eigenvectors.transpose() * g;  // eq. (10)
    double expected = 0;
    for (int i = 0; i < 3; ++i) expected += model.weights[i] * h[i];
    double rest = 0;
    for (int i = 3; i < kFeatureDims; ++i) rest += model.weights[i] * h[i];
    expected += model.noise / 9.0 * rest;
    EXPECT_NEAR(z[t], expected, 1e-12);
  }
}

TEST(Ppca, SignConventionLargestComponentPositive) {
  const PpcaModel model = fit_ppca(random_features(200, 11), PpcaParams{});
  for (int i = 0; i < kFeatureDims; ++i) {
    Eigen::Index largest = 0;
    model.eigenvectors.col(i).cwiseAbs().maxCoeff(&largest);
    EXPECT_GT(model.eigenvectors(largest, i), 0.0) << "eigenvector " << i;
  }
}

TEST(Ppca, PreviousModelKeepsSignsContinuous) {
  const FeatureMatrix features = random_features(200, 5);
  PpcaModel flipped = fit_ppca(features, PpcaParams{});
  flipped.eigenvectors = -flipped.eigenvectors;
  const Vector12 mean = features.colwise().mean().transpose();
  const Eigen::MatrixXd centred = features.rowwise() - mean.transpose();
  const Matrix12 covariance = centred.transpose() * centred / 200.0;
  const PpcaModel next = fit_ppca(mean, covariance, PpcaParams{}, &flipped);
  for (int i = 0; i < kFeatureDims; ++i)
    EXPECT_GT(next.eigenvectors.col(i).dot(flipped.eigenvectors.col(i)), 0.0);
}

TEST(Ppca, RejectsInvalidQ) {
  PpcaParams params;
  params.q = 12;
  EXPECT_THROW((void)fit_ppca(random_features(50, 1), params), std::invalid_argument);
}

TEST(Smoothing, KernelIsNormalisedAndTruncatedAtThreeSigma) {
  const Eigen::VectorXd kernel = gaussian_kernel(7.0);
  EXPECT_EQ(kernel.size(), 2 * 21 + 1);
  EXPECT_NEAR(kernel.sum(), 1.0, 1e-12);
  EXPECT_NEAR(kernel[21] / kernel[28], std::exp(0.5), 1e-12);  // one sigma away
}

TEST(Smoothing, PreservesConstantsAndLinesIncludingEdges) {
  const Eigen::VectorXd constant = Eigen::VectorXd::Constant(100, 3.5);
  EXPECT_NEAR((gaussian_smooth(constant, 7.0) - constant).cwiseAbs().maxCoeff(), 0.0, 1e-12);
  const Eigen::VectorXd line = Eigen::VectorXd::LinSpaced(100, 0.0, 99.0);
  const Eigen::VectorXd smoothed = gaussian_smooth(line, 7.0);
  EXPECT_NEAR(smoothed[50], 50.0, 1e-9);  // symmetric kernel: interior lines pass unchanged
  EXPECT_GT(smoothed[0], 0.0);            // edge: renormalised one-sided kernel pulls inwards
}

TEST(Smoothing, RemovesHighFrequencyNoise) {
  Eigen::VectorXd signal(400);
  for (int t = 0; t < 400; ++t) signal[t] = (t % 2 == 0 ? 1.0 : -1.0);
  EXPECT_LT(gaussian_smooth(signal, 7.0).segment(30, 340).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(Normalisation, MapsToZeroTo180) {
  Eigen::VectorXd signal(4);
  signal << -2.0, 0.0, 2.0, 1.0;
  const Eigen::VectorXd normalised = normalise_to_180(signal);
  EXPECT_DOUBLE_EQ(normalised[0], 0.0);
  EXPECT_DOUBLE_EQ(normalised[2], 180.0);
  EXPECT_DOUBLE_EQ(normalised[1], 90.0);
  EXPECT_EQ(normalise_to_180(Eigen::VectorXd::Constant(5, 2.0)), Eigen::VectorXd::Zero(5));
}

}  // namespace
}  // namespace mocapseg
