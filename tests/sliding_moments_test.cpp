#include "mocapseg/sliding_moments.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "mocapseg/ccf.hpp"
#include "mocapseg/features.hpp"

namespace mocapseg {
namespace {

using Moments12 = SlidingMoments<kFeatureDims>;

/// Rows that look like features at the worst for running sums: a large offset (~1e3, per
/// dimension), a slow random walk and unit noise.
class DriftingRows {
 public:
  explicit DriftingRows(std::uint64_t seed) : rng_(seed) {
    for (int j = 0; j < kFeatureDims; ++j) walk_[j] = 1000.0 * (1.0 + 0.1 * j);
  }
  FeatureRow next() {
    FeatureRow row;
    for (int j = 0; j < kFeatureDims; ++j) {
      walk_[j] += 0.05 * normal_(rng_);
      row[j] = walk_[j] + (0.5 + 0.1 * j) * normal_(rng_);
    }
    return row;
  }

 private:
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_;
  FeatureRow walk_;
};

/// Two-pass mean and population covariance of the rows held, independently of the running sums.
struct Direct {
  Vector12 mean = Vector12::Zero();
  Matrix12 covariance = Matrix12::Zero();
};
Direct two_pass(const RingBuffer<Vector12>& rows) {
  Direct d;
  const double n = static_cast<double>(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) d.mean += rows[i];
  d.mean /= n;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Vector12 c = rows[i] - d.mean;
    d.covariance += c * c.transpose();
  }
  d.covariance /= n;
  return d;
}

double relative_error(const Eigen::MatrixXd& got, const Eigen::MatrixXd& want) {
  return (got - want).norm() / std::max(want.norm(), 1e-300);
}

void expect_matches_two_pass(const Moments12& moments, double tolerance) {
  const Direct direct = two_pass(moments.rows());
  EXPECT_LE(relative_error(moments.mean(), direct.mean), tolerance);
  EXPECT_LE(relative_error(moments.covariance(), direct.covariance), tolerance)
      << "after " << moments.rows().total_pushed() << " pushes";
}

TEST(SlidingMoments, EmptyIsZero) {
  const Moments12 moments(10);
  EXPECT_EQ(moments.count(), 0u);
  EXPECT_TRUE(moments.mean().isZero());
  EXPECT_TRUE(moments.covariance().isZero());
  EXPECT_THROW(Moments12(0), std::invalid_argument);
  EXPECT_THROW(Moments12(10, 0), std::invalid_argument);
}

TEST(SlidingMoments, MatchesTwoPassBeforeTheWindowFills) {
  Moments12 moments(600);
  DriftingRows rows(11);
  for (int t = 0; t < 599; ++t) {
    moments.push(rows.next());
    ASSERT_EQ(moments.count(), static_cast<std::size_t>(t + 1));
    ASSERT_FALSE(moments.full());
    expect_matches_two_pass(moments, 1e-9);
  }
  moments.push(rows.next());
  EXPECT_TRUE(moments.full());
  expect_matches_two_pass(moments, 1e-9);
}

TEST(SlidingMoments, MatchesTwoPassAfterAMillionPushes) {
  constexpr std::size_t window = 600;
  Moments12 moments(window);
  DriftingRows rows(2024);
  constexpr int pushes = 1'000'000;
  for (int t = 1; t <= pushes; ++t) {
    moments.push(rows.next());
    // Check just before a recompute (where drift since the last one is largest) and at odd
    // points in between.
    if (t % 99'991 == 0 || t % 200'000 == 599) expect_matches_two_pass(moments, 1e-9);
  }
  EXPECT_EQ(moments.count(), window);
  expect_matches_two_pass(moments, 1e-9);
}

TEST(SlidingMoments, RareRecomputesStayAccurateThanksToTheShift) {
  // One recompute per 50 windows: the running update alone carries the sums that long.
  Moments12 moments(100, 5000);
  DriftingRows rows(5);
  for (int t = 1; t <= 20'000; ++t) {
    moments.push(rows.next());
    if (t % 4999 == 0) expect_matches_two_pass(moments, 1e-8);
  }
}

TEST(SlidingMoments, WindowOfOneHasZeroCovariance) {
  SlidingMoments<3> moments(1);
  moments.push(Eigen::Vector3d(1, 2, 3));
  moments.push(Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(moments.count(), 1u);
  EXPECT_TRUE(moments.mean().isApprox(Eigen::Vector3d(4, 5, 6)));
  EXPECT_TRUE(moments.covariance().isZero(1e-12));
}

TEST(SlidingMoments, TakesRowsAndColumnsAndForgetsOnClear) {
  SlidingMoments<2> moments(3, 1);
  moments.push(Eigen::RowVector2d(1, 10));
  moments.push(Eigen::Vector2d(3, 30));
  EXPECT_TRUE(moments.mean().isApprox(Eigen::Vector2d(2, 20)));
  Eigen::Matrix2d expected;
  expected << 1, 10, 10, 100;  // population: divided by 2
  EXPECT_TRUE(moments.covariance().isApprox(expected));
  moments.clear();
  EXPECT_EQ(moments.count(), 0u);
  moments.push(Eigen::Vector2d(-5, 5));
  EXPECT_TRUE(moments.mean().isApprox(Eigen::Vector2d(-5, 5)));
  EXPECT_TRUE(moments.covariance().isZero());
}

TEST(SlidingMoments, FeedsFitPpcaLikeTheWholeWindow) {
  constexpr int frames = 300;
  FeatureMatrix features(frames, kFeatureDims);
  DriftingRows rows(9);
  Moments12 moments(200);
  for (int t = 0; t < frames; ++t) {
    features.row(t) = rows.next();
    moments.push(features.row(t));
  }
  const FeatureMatrix last = features.bottomRows(200);
  const PpcaModel streamed = fit_ppca(moments.mean(), moments.covariance(), PpcaParams{});
  const PpcaModel offline = fit_ppca(last, PpcaParams{});
  EXPECT_LE(relative_error(streamed.eigenvalues, offline.eigenvalues), 1e-9);
  EXPECT_LE(relative_error(streamed.direction, offline.direction), 1e-6);
}

}  // namespace
}  // namespace mocapseg
