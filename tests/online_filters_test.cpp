#include "mocapseg/online_filters.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "mocapseg/ccf.hpp"
#include "mocapseg/coarse.hpp"

namespace mocapseg {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::VectorXd random_signal(int frames, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  Eigen::VectorXd signal(frames);
  double walk = 0;
  for (int t = 0; t < frames; ++t) {
    walk += normal(rng);
    signal[t] = walk + 3.0 * normal(rng);
  }
  return signal;
}

/// Feeds the whole signal, then finish(): what a streaming run produces.
std::vector<double> smooth_online(const Eigen::VectorXd& signal, double sigma) {
  OnlineGaussianSmoother smoother(sigma);
  std::vector<double> out;
  for (Eigen::Index t = 0; t < signal.size(); ++t) {
    const auto value = smoother.push(signal[t]);
    EXPECT_EQ(value.has_value(), t >= smoother.delay()) << "frame " << t;
    if (value) out.push_back(*value);
  }
  for (double value : smoother.finish()) out.push_back(value);
  return out;
}

void expect_smoother_matches(const Eigen::VectorXd& signal, double sigma) {
  const Eigen::VectorXd offline = gaussian_smooth(signal, sigma);
  const std::vector<double> online = smooth_online(signal, sigma);
  ASSERT_EQ(online.size(), static_cast<std::size_t>(offline.size()))
      << "sigma " << sigma << ", " << signal.size() << " frames";
  for (Eigen::Index t = 0; t < offline.size(); ++t)
    ASSERT_NEAR(online[static_cast<std::size_t>(t)], offline[t],
                1e-12 * std::max(1.0, std::abs(offline[t])))
        << "sigma " << sigma << ", " << signal.size() << " frames, frame " << t;
}

TEST(OnlineFilters, SmootherDelayIsTheKernelRadius) {
  EXPECT_EQ(OnlineGaussianSmoother(1.0).delay(), 3);
  EXPECT_EQ(OnlineGaussianSmoother(7.0).delay(), 21);
  EXPECT_EQ(OnlineGaussianSmoother(12.5).delay(), 38);
  EXPECT_EQ(OnlineGaussianSmoother(12.5).delay(),
            static_cast<int>((gaussian_kernel(12.5).size() - 1) / 2));
}

TEST(OnlineFilters, SmootherEqualsGaussianSmooth) {
  for (double sigma : {1.0, 7.0, 12.5}) {
    const int radius = OnlineGaussianSmoother(sigma).delay();
    for (int frames : {radius + 1, 2 * radius, 2 * radius + 1, 2 * radius + 2, 1000})
      expect_smoother_matches(random_signal(frames, static_cast<std::uint64_t>(frames)), sigma);
  }
}

TEST(OnlineFilters, SmootherEqualsGaussianSmoothOnSignalsShorterThanTheKernel) {
  for (double sigma : {1.0, 7.0, 12.5}) {
    const int radius = OnlineGaussianSmoother(sigma).delay();
    for (int frames : {0, 1, 2, radius - 1, radius})
      expect_smoother_matches(random_signal(frames, 3), sigma);
  }
}

TEST(OnlineFilters, SmootherWithoutKernelIsTheIdentityAndIsReusable) {
  OnlineGaussianSmoother identity(0.0);
  EXPECT_EQ(identity.delay(), 0);
  EXPECT_EQ(identity.push(4.5).value_or(-1.0), 4.5);
  EXPECT_TRUE(identity.finish().empty());

  OnlineGaussianSmoother smoother(7.0);
  for (int t = 0; t < 50; ++t) (void)smoother.push(1e6);
  (void)smoother.finish();  // a new signal must not see the old samples
  EXPECT_EQ(smoother.frames_pushed(), 0u);
  const Eigen::VectorXd signal = random_signal(80, 2);
  std::vector<double> out;
  for (Eigen::Index t = 0; t < signal.size(); ++t)
    if (const auto v = smoother.push(signal[t])) out.push_back(*v);
  smoother.finish([&out](double v) { out.push_back(v); });
  const Eigen::VectorXd offline = gaussian_smooth(signal, 7.0);
  ASSERT_EQ(out.size(), 80u);
  for (Eigen::Index t = 0; t < 80; ++t)
    EXPECT_NEAR(out[static_cast<std::size_t>(t)], offline[t], 1e-12 * std::abs(offline[t]) + 1e-12);
}

/// The streaming extrema of a whole signal, checked as they come: confirmation after the
/// extremum, at the first later frame that fell by h (or the next frame without hysteresis).
std::vector<ConfirmedExtremum> extrema_online(const Eigen::VectorXd& signal, double h, int sign) {
  OnlineExtrema filter(h, sign);
  std::vector<ConfirmedExtremum> out;
  for (Eigen::Index t = 0; t < signal.size(); ++t) {
    if (const auto found = filter.push(signal[t])) {
      EXPECT_EQ(found->confirmed_at, static_cast<int>(t));
      out.push_back(*found);
    }
  }
  filter.finish();
  return out;
}

/// Frames after `frame` until the signal is first at least h below (above, for minima) it.
int expected_delay(const Eigen::VectorXd& signal, const Extremum& e, double h, int sign) {
  if (h == 0) return 1;
  for (auto s = static_cast<Eigen::Index>(e.frame) + 1; s < signal.size(); ++s)
    if (sign * (e.value - signal[s]) >= h) return static_cast<int>(s) - e.frame;
  return -1;
}

std::string describe(const Eigen::VectorXd& signal) {
  std::string text;
  for (Eigen::Index t = 0; t < signal.size() && t < 40; ++t) text += std::to_string(signal[t]) + " ";
  return text;
}

/// The online extrema equal local_maxima / local_minima exactly: frames, values, order.
void expect_extrema_match(const Eigen::VectorXd& signal, double h) {
  for (int sign : {+1, -1}) {
    const std::vector<Extremum> offline = sign > 0 ? local_maxima(signal, h) : local_minima(signal, h);
    const std::vector<ConfirmedExtremum> online = extrema_online(signal, h, sign);
    ASSERT_EQ(online.size(), offline.size())
        << "h " << h << " sign " << sign << " signal " << describe(signal);
    for (std::size_t k = 0; k < offline.size(); ++k) {
      ASSERT_EQ(online[k].extremum.frame, offline[k].frame)
          << "h " << h << " sign " << sign << " #" << k << " signal " << describe(signal);
      ASSERT_EQ(online[k].extremum.value, offline[k].value);
      ASSERT_EQ(online[k].delay(), expected_delay(signal, offline[k], h, sign));
    }
  }
}

TEST(OnlineFilters, ExtremaEqualOfflineOnRandomSmoothedSignals) {
  int extrema = 0;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    const Eigen::VectorXd signal =
        normalise_to_180(gaussian_smooth(random_signal(1500, seed), seed % 2 ? 3.0 : 7.0));
    for (double h : {0.0, 2.5, 10.0}) {
      expect_extrema_match(signal, h);
      extrema += static_cast<int>(local_maxima(signal, h).size());
    }
  }
  EXPECT_GT(extrema, 1000);  // the comparison saw plenty of extrema
}

TEST(OnlineFilters, ExtremaEqualOfflineOnSinesWithPlateaus) {
  for (int period : {20, 57, 100}) {
    Eigen::VectorXd clipped(800), stepped(800), shoulders(800);
    for (int t = 0; t < 800; ++t) {
      const double s = 90.0 + 80.0 * std::sin(2.0 * kPi * t / period);
      clipped[t] = std::clamp(s, 30.0, 150.0);           // flat tops and bottoms
      stepped[t] = 6.0 * std::round(s / 6.0);            // plateaus everywhere, equal peaks
      shoulders[t] = s + 3.0 * std::round(std::sin(0.7 * t));  // flat shoulders on the slopes
    }
    for (double h : {0.0, 2.5, 10.0}) {
      expect_extrema_match(clipped, h);
      expect_extrema_match(stepped, h);
      expect_extrema_match(shoulders, h);
    }
  }
}

TEST(OnlineFilters, ExtremaEqualOfflineOnEverySmallIntegerSignal) {
  // Exhaustive over short signals of few levels: every arrangement of ties, plateaus and
  // near-misses of the hysteresis.
  constexpr int length = 8, levels = 4;
  int combinations = 1;
  for (int i = 0; i < length; ++i) combinations *= levels;
  Eigen::VectorXd signal(length);
  for (int code = 0; code < combinations; ++code) {
    int rest = code;
    for (int i = 0; i < length; ++i, rest /= levels) signal[i] = rest % levels;
    for (double h : {0.0, 1.0, 2.0, 2.5, 3.0}) {
      expect_extrema_match(signal, h);
      if (testing::Test::HasFatalFailure()) return;
    }
  }
}

TEST(OnlineFilters, EqualPeaksWithoutAFallBetweenKeepTheFirst) {
  // local_peaks' documented rule (the streaming-friendly one): the second 10 has not fallen by
  // h = 10 since the first, so only frame 1 is a maximum.
  Eigen::VectorXd signal(5);
  signal << 0, 10, 5, 10, -5;
  const auto maxima = local_maxima(signal, 10.0);
  ASSERT_EQ(maxima.size(), 1u);
  EXPECT_EQ(maxima[0].frame, 1);
  const auto online = extrema_online(signal, 10.0, +1);
  ASSERT_EQ(online.size(), 1u);
  EXPECT_EQ(online[0].extremum.frame, 1);
  EXPECT_EQ(online[0].confirmed_at, 4);
  EXPECT_EQ(online[0].delay(), 3);
  // With a fall of h between them both count.
  Eigen::VectorXd apart(6);
  apart << 0, 10, 0, 10, 0, 1;
  EXPECT_EQ(local_maxima(apart, 10.0).size(), 2u);
  EXPECT_EQ(extrema_online(apart, 10.0, +1).size(), 2u);
}

TEST(OnlineFilters, ExtremaConfirmAsSoonAsPossible) {
  Eigen::VectorXd signal(9);
  signal << 5, 1, 4, 3, 9, 8, 2, 4, 0;
  OnlineExtrema none = OnlineExtrema::maxima(0.0);
  OnlineExtrema some = OnlineExtrema::maxima(5.0);
  std::vector<std::pair<int, int>> found_none, found_some;  // (frame, confirmed_at)
  for (Eigen::Index t = 0; t < signal.size(); ++t) {
    if (const auto e = none.push(signal[t])) found_none.emplace_back(e->extremum.frame, e->confirmed_at);
    if (const auto e = some.push(signal[t])) found_some.emplace_back(e->extremum.frame, e->confirmed_at);
    if (t == 5) {
      ASSERT_TRUE(some.pending().has_value());  // 9 waits for a fall to 4
      EXPECT_EQ(some.pending()->frame, 4);
    }
  }
  EXPECT_EQ(found_none, (std::vector<std::pair<int, int>>{{2, 3}, {4, 5}, {7, 8}}));
  EXPECT_EQ(found_some, (std::vector<std::pair<int, int>>{{4, 6}}));
  EXPECT_EQ(some.frames_pushed(), 9);
  some.finish();
  EXPECT_EQ(some.frames_pushed(), 0);
  EXPECT_FALSE(some.pending().has_value());
}

TEST(OnlineFilters, ExtremaRejectInvalidParameters) {
  EXPECT_THROW(OnlineExtrema(-1.0, 1), std::invalid_argument);
  EXPECT_THROW(OnlineExtrema(std::nan(""), 1), std::invalid_argument);
  EXPECT_THROW(OnlineExtrema(1.0, 0), std::invalid_argument);
  EXPECT_EQ(OnlineExtrema::minima(2.0).sign(), -1);
  EXPECT_EQ(OnlineExtrema::maxima(2.0).hysteresis(), 2.0);
}

}  // namespace
}  // namespace mocapseg
