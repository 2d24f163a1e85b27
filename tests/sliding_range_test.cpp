#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "mocapseg/online_filters.hpp"

namespace mocapseg {
namespace {

TEST(SlidingRange, EqualsBruteForceOverTheWindow) {
  std::mt19937_64 rng(3);
  for (std::size_t window : {1u, 2u, 7u, 100u}) {
    SlidingRange range(window);
    std::vector<double> values;
    for (int t = 0; t < 2000; ++t) {
      // Coarse values make ties common: equal samples must not break the queues.
      values.push_back(static_cast<double>(rng() % 17));
      range.push(values.back());
      const auto first = values.end() - static_cast<std::ptrdiff_t>(std::min(window, values.size()));
      ASSERT_EQ(range.low(), *std::min_element(first, values.end())) << "t=" << t;
      ASSERT_EQ(range.high(), *std::max_element(first, values.end())) << "t=" << t;
    }
  }
}

}  // namespace
}  // namespace mocapseg
