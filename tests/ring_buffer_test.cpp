#include "mocapseg/ring_buffer.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace mocapseg {
namespace {

template <class T>
std::vector<T> contents(const RingBuffer<T>& ring) {
  std::vector<T> out;
  for (std::size_t i = 0; i < ring.size(); ++i) out.push_back(ring[i]);
  return out;
}

/// Counts every construction (of any kind) and destruction, so a test can check that each
/// element the buffer built it also destroyed.
struct Tracked {
  static inline int constructed = 0;
  static inline int destroyed = 0;
  static int alive() { return constructed - destroyed; }
  static void reset_counts() { constructed = destroyed = 0; }

  int value = 0;
  explicit Tracked(int v) : value(v) { ++constructed; }
  Tracked(const Tracked& other) : value(other.value) { ++constructed; }
  Tracked(Tracked&& other) noexcept : value(other.value) { ++constructed; }
  Tracked& operator=(const Tracked&) = default;
  Tracked& operator=(Tracked&&) = default;
  ~Tracked() { ++destroyed; }
};

/// Its constructor throws when asked to: for the exception guarantee.
struct Fragile {
  int value = 0;
  explicit Fragile(int v) : value(v) {
    if (v < 0) throw std::runtime_error("negative");
  }
};

TEST(RingBuffer, StartsEmptyWithItsCapacity) {
  const RingBuffer<int> ring(4);
  EXPECT_TRUE(ring.empty());
  EXPECT_FALSE(ring.full());
  EXPECT_EQ(ring.size(), 0u);
  EXPECT_EQ(ring.capacity(), 4u);
  EXPECT_EQ(ring.total_pushed(), 0u);
  EXPECT_THROW(RingBuffer<int>(0), std::invalid_argument);
}

TEST(RingBuffer, OverwritesTheOldestInOrder) {
  RingBuffer<int> ring(3);
  EXPECT_FALSE(ring.push_back(1));
  EXPECT_FALSE(ring.push_back(2));
  EXPECT_FALSE(ring.push_back(3));
  EXPECT_TRUE(ring.full());
  EXPECT_EQ(contents(ring), (std::vector<int>{1, 2, 3}));
  EXPECT_TRUE(ring.push_back(4));
  EXPECT_EQ(contents(ring), (std::vector<int>{2, 3, 4}));
  EXPECT_TRUE(ring.push_back(5));
  EXPECT_EQ(contents(ring), (std::vector<int>{3, 4, 5}));
  EXPECT_EQ(ring.front(), 3);
  EXPECT_EQ(ring.back(), 5);
  EXPECT_EQ(ring.size(), 3u);
}

TEST(RingBuffer, WrapsAroundManyTimes) {
  RingBuffer<int> ring(5);
  for (int i = 0; i < 1003; ++i) {
    (void)ring.push_back(i);
    const int oldest = std::max(0, i - 4);
    ASSERT_EQ(ring.front(), oldest);
    ASSERT_EQ(ring.back(), i);
    for (std::size_t k = 0; k < ring.size(); ++k) ASSERT_EQ(ring[k], oldest + static_cast<int>(k));
  }
  ring.front() = -1;  // mutable access reaches the element held
  EXPECT_EQ(ring[0], -1);
}

TEST(RingBuffer, CapacityOneHoldsTheNewest) {
  RingBuffer<int> ring(1);
  EXPECT_FALSE(ring.push_back(7));
  EXPECT_TRUE(ring.full());
  for (int i = 8; i < 12; ++i) {
    EXPECT_TRUE(ring.push_back(i));
    EXPECT_EQ(ring.size(), 1u);
    EXPECT_EQ(ring.front(), i);
    EXPECT_EQ(ring.back(), i);
    EXPECT_EQ(ring.at_absolute(static_cast<std::size_t>(i - 7)), i);
  }
}

TEST(RingBuffer, AbsoluteIndexingCountsEveryPush) {
  RingBuffer<int> ring(4);
  for (int i = 0; i < 10; ++i) (void)ring.push_back(100 + i);
  EXPECT_EQ(ring.total_pushed(), 10u);
  EXPECT_EQ(ring.first_absolute(), 6u);
  for (std::size_t n = 6; n < 10; ++n) EXPECT_EQ(ring.at_absolute(n), 100 + static_cast<int>(n));
  EXPECT_FALSE(ring.holds_absolute(5));
  EXPECT_TRUE(ring.holds_absolute(6));
  EXPECT_FALSE(ring.holds_absolute(10));
  for (std::size_t n : {0u, 5u, 10u, 1000u}) {
    try {
      (void)ring.at_absolute(n);
      ADD_FAILURE() << "no throw for " << n;
    } catch (const std::out_of_range& error) {
      const std::string message = error.what();
      EXPECT_NE(message.find(std::to_string(n)), std::string::npos) << message;
      EXPECT_NE(message.find("[6, 10)"), std::string::npos) << message;
    }
  }
  // clear() forgets the elements but not the count: absolute indices stay frame numbers.
  ring.clear();
  EXPECT_TRUE(ring.empty());
  EXPECT_EQ(ring.total_pushed(), 10u);
  EXPECT_THROW((void)ring.at_absolute(9), std::out_of_range);
  (void)ring.push_back(42);
  EXPECT_EQ(ring.at_absolute(10), 42);
  EXPECT_EQ(ring.first_absolute(), 10u);
}

TEST(RingBuffer, ElementLifetimesBalance) {
  Tracked::reset_counts();
  {
    RingBuffer<Tracked> ring(3);
    for (int i = 0; i < 10; ++i) {
      (void)ring.push_back(Tracked(i));
      // Overwritten elements are destroyed at once, not when the slot is reused later.
      EXPECT_EQ(Tracked::alive(), static_cast<int>(ring.size()));
    }
    EXPECT_EQ(ring.front().value, 7);
    (void)ring.emplace_back(10);
    (void)ring.push_back(ring.front());  // an element of the buffer itself, while full
    EXPECT_EQ(ring.back().value, 8);
    EXPECT_EQ(Tracked::alive(), 3);
    ring.clear();
    EXPECT_EQ(Tracked::alive(), 0);
    (void)ring.emplace_back(1);
    (void)ring.emplace_back(2);
    RingBuffer<Tracked> copy = ring;
    EXPECT_EQ(Tracked::alive(), 4);
    RingBuffer<Tracked> moved = std::move(copy);
    EXPECT_EQ(Tracked::alive(), 4);
    EXPECT_EQ(moved.back().value, 2);
    EXPECT_TRUE(copy.empty());  // NOLINT(bugprone-use-after-move): documented moved-from state
  }
  EXPECT_GT(Tracked::constructed, 0);
  EXPECT_EQ(Tracked::constructed, Tracked::destroyed);
}

TEST(RingBuffer, HoldsMoveOnlyTypes) {
  RingBuffer<std::unique_ptr<int>> ring(2);
  for (int i = 0; i < 5; ++i) (void)ring.push_back(std::make_unique<int>(i));
  EXPECT_EQ(*ring.front(), 3);
  EXPECT_EQ(*ring.back(), 4);
  (void)ring.emplace_back(new int(5));
  EXPECT_EQ(*ring.front(), 4);
  EXPECT_EQ(*ring.at_absolute(5), 5);
  RingBuffer<std::unique_ptr<int>> other(1);
  other = std::move(ring);
  EXPECT_EQ(other.capacity(), 2u);
  EXPECT_EQ(*other.back(), 5);
}

TEST(RingBuffer, ThrowingConstructorLeavesItUnchanged) {
  RingBuffer<Fragile> ring(2);
  (void)ring.emplace_back(1);
  EXPECT_THROW((void)ring.emplace_back(-1), std::runtime_error);
  EXPECT_EQ(ring.size(), 1u);
  (void)ring.emplace_back(2);
  EXPECT_THROW((void)ring.emplace_back(-1), std::runtime_error);  // full: oldest must survive
  EXPECT_EQ(ring.size(), 2u);
  EXPECT_EQ(ring.front().value, 1);
  EXPECT_EQ(ring.back().value, 2);
  EXPECT_EQ(ring.total_pushed(), 2u);
}

}  // namespace
}  // namespace mocapseg
