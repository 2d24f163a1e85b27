#include "mocapseg/spsc_ring.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

namespace mocapseg {
namespace {

/// Counts every construction and destruction (atomically: the two-thread tests build and
/// destroy elements on both threads), so a test can check that each element built was destroyed.
struct Tracked {
  static inline std::atomic<long> constructed{0};
  static inline std::atomic<long> destroyed{0};
  static long alive() { return constructed.load() - destroyed.load(); }
  static void reset_counts() { constructed = destroyed = 0; }

  std::uint64_t value = 0;
  Tracked() { ++constructed; }
  explicit Tracked(std::uint64_t v) : value(v) { ++constructed; }
  Tracked(const Tracked& other) : value(other.value) { ++constructed; }
  Tracked(Tracked&& other) noexcept : value(other.value) { ++constructed; }
  Tracked& operator=(const Tracked&) = default;
  Tracked& operator=(Tracked&&) noexcept = default;
  ~Tracked() { ++destroyed; }
};

template <class T>
std::vector<T> drain(SpscRing<T>& ring) {
  std::vector<T> out;
  T value{};
  while (ring.try_pop(value)) out.push_back(value);
  return out;
}

TEST(SpscRing, CapacityMustBeAPowerOfTwo) {
  for (std::size_t bad : std::initializer_list<std::size_t>{0, 3, 6, 100, 1023})
    EXPECT_THROW(SpscRing<int>{bad}, std::invalid_argument) << bad;
  for (std::size_t good : std::initializer_list<std::size_t>{1, 2, 4, 1024}) {
    const SpscRing<int> ring(good);
    EXPECT_EQ(ring.capacity(), good);
    EXPECT_EQ(ring.size_approx(), 0U);
    EXPECT_EQ(ring.policy(), OverflowPolicy::drop_oldest);  // the live default
  }
}

TEST(SpscRing, FifoAcrossManyWraparounds) {
  SpscRing<int> ring(4, OverflowPolicy::drop_newest);
  int next_in = 0, next_out = 0;
  for (int round = 0; round < 50; ++round) {  // 3 in, 3 out: the slots rotate past the end
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(ring.try_push(next_in++));
    EXPECT_EQ(ring.size_approx(), 3U);
    int value = -1;
    for (int i = 0; i < 3; ++i) {
      ASSERT_TRUE(ring.try_pop(value));
      EXPECT_EQ(value, next_out++);
    }
    EXPECT_FALSE(ring.try_pop(value));
  }
  EXPECT_EQ(ring.pushed(), 150U);
  EXPECT_EQ(ring.dropped(), 0U);
}

TEST(SpscRing, TryPushRefusesWhenFullAndKeepsTheValue) {
  for (OverflowPolicy policy :
       {OverflowPolicy::drop_oldest, OverflowPolicy::drop_newest, OverflowPolicy::block}) {
    SpscRing<std::unique_ptr<int>> ring(2, policy);
    EXPECT_TRUE(ring.try_push(std::make_unique<int>(1)));
    EXPECT_TRUE(ring.try_push(std::make_unique<int>(2)));
    auto third = std::make_unique<int>(3);
    EXPECT_FALSE(ring.try_push(std::move(third)));
    ASSERT_NE(third, nullptr);  // not moved from: the caller still owns it
    EXPECT_EQ(*third, 3);
    EXPECT_EQ(ring.size_approx(), 2U);
    EXPECT_EQ(ring.pushed(), 2U);  // try_push counts only what it accepted
    EXPECT_EQ(ring.dropped(), 0U);
    std::unique_ptr<int> out;
    ASSERT_TRUE(ring.try_pop(out));
    EXPECT_EQ(*out, 1);
  }
}

TEST(SpscRing, DropOldestKeepsTheNewest) {
  SpscRing<int> ring(4);
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(ring.push(i));
  EXPECT_EQ(ring.size_approx(), 4U);
  EXPECT_EQ(ring.pushed(), 10U);
  EXPECT_EQ(ring.dropped(), 6U);
  EXPECT_EQ(drain(ring), (std::vector<int>{6, 7, 8, 9}));
  // After the overwrites the ring is an ordinary FIFO again.
  EXPECT_TRUE(ring.push(10));
  EXPECT_TRUE(ring.push(11));
  EXPECT_EQ(drain(ring), (std::vector<int>{10, 11}));
  EXPECT_EQ(ring.dropped(), 6U);
}

TEST(SpscRing, DropOldestInterleavedWithPops) {
  SpscRing<int> ring(2);
  ring.push(0);
  ring.push(1);
  ring.push(2);  // drops 0
  int value = -1;
  ASSERT_TRUE(ring.try_pop(value));
  EXPECT_EQ(value, 1);
  ring.push(3);
  ring.push(4);  // drops 2
  EXPECT_EQ(drain(ring), (std::vector<int>{3, 4}));
  EXPECT_EQ(ring.pushed(), 5U);
  EXPECT_EQ(ring.dropped(), 2U);
}

TEST(SpscRing, DropNewestKeepsTheOldest) {
  SpscRing<int> ring(4, OverflowPolicy::drop_newest);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(ring.push(i), i < 4) << i;
  EXPECT_EQ(ring.pushed(), 10U);
  EXPECT_EQ(ring.dropped(), 6U);
  EXPECT_EQ(drain(ring), (std::vector<int>{0, 1, 2, 3}));
}

TEST(SpscRing, BlockWaitsForTheConsumerAndLosesNothing) {
  constexpr std::uint64_t kCount = 100000;
  SpscRing<std::uint64_t> ring(2, OverflowPolicy::block);  // the producer blocks nearly every push
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kCount; ++i) ring.push(i);
  });
  // No ASSERT inside the loop: returning early would leave the producer blocked on a full ring.
  std::uint64_t expected = 0, value = 0, out_of_order = 0;
  while (expected < kCount) {
    if (!ring.try_pop(value)) {
      std::this_thread::yield();
      continue;
    }
    if (value != expected) ++out_of_order;
    ++expected;
  }
  producer.join();
  EXPECT_EQ(out_of_order, 0U);
  EXPECT_EQ(ring.pushed(), kCount);
  EXPECT_EQ(ring.dropped(), 0U);
  EXPECT_FALSE(ring.try_pop(value));
}

TEST(SpscRing, EveryElementBuiltIsDestroyed) {
  for (OverflowPolicy policy :
       {OverflowPolicy::drop_oldest, OverflowPolicy::drop_newest, OverflowPolicy::block}) {
    Tracked::reset_counts();
    {
      SpscRing<Tracked> ring(4, policy);
      const bool may_overflow = policy != OverflowPolicy::block;  // block would wait forever
      for (std::uint64_t i = 0; i < (may_overflow ? 11U : 4U); ++i) ring.push(Tracked(i));
      Tracked out;
      ASSERT_TRUE(ring.try_pop(out));
      EXPECT_EQ(out.value, policy == OverflowPolicy::drop_oldest ? 7U : 0U);
      // Three elements still inside, plus `out`.
      EXPECT_EQ(Tracked::alive(), 4);
    }  // the ring destroys what it still holds
    EXPECT_EQ(Tracked::alive(), 0)
        << "constructed " << Tracked::constructed << ", destroyed " << Tracked::destroyed;
  }
}

/// Producer pushes `count` sequence numbers through `ring` while this thread consumes; returns
/// what the consumer received, checking on the way that it only ever increases.
template <class T>
std::vector<std::uint64_t> run_two_threads(SpscRing<T>& ring, std::uint64_t count) {
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < count; ++i) ring.push(T(i));
    done.store(true, std::memory_order_release);
  });
  std::vector<std::uint64_t> received;
  received.reserve(count);
  T value{};
  const auto take = [&] {
    if (!ring.try_pop(value)) return false;
    const std::uint64_t number = [&] {
      if constexpr (std::is_same_v<T, Tracked>)
        return value.value;
      else
        return static_cast<std::uint64_t>(value);
    }();
    if (!received.empty()) {
      EXPECT_GT(number, received.back());
    }
    received.push_back(number);
    return true;
  };
  for (;;) {
    if (take()) continue;
    if (done.load(std::memory_order_acquire)) {  // every push is visible now: drain and stop
      while (take()) {
      }
      break;
    }
    std::this_thread::yield();
  }
  producer.join();
  return received;
}

TEST(SpscRing, TwoThreadStressDropOldest) {
  constexpr std::uint64_t kCount = 1000000;
  SpscRing<std::uint64_t> ring(64);  // small, so that the producer laps the consumer often
  const std::vector<std::uint64_t> received = run_two_threads(ring, kCount);
  EXPECT_EQ(ring.pushed(), kCount);
  EXPECT_EQ(received.size() + ring.dropped(), kCount);
  EXPECT_FALSE(received.empty());
}

TEST(SpscRing, TwoThreadStressDropNewest) {
  constexpr std::uint64_t kCount = 1000000;
  SpscRing<std::uint64_t> ring(64, OverflowPolicy::drop_newest);
  const std::vector<std::uint64_t> received = run_two_threads(ring, kCount);
  EXPECT_EQ(ring.pushed(), kCount);
  EXPECT_EQ(received.size() + ring.dropped(), kCount);
  ASSERT_FALSE(received.empty());
  EXPECT_EQ(received.front(), 0U);  // the oldest element is never dropped
}

TEST(SpscRing, TwoThreadStressBlock) {
  constexpr std::uint64_t kCount = 1000000;
  SpscRing<std::uint64_t> ring(64, OverflowPolicy::block);
  const std::vector<std::uint64_t> received = run_two_threads(ring, kCount);
  EXPECT_EQ(ring.dropped(), 0U);
  ASSERT_EQ(received.size(), kCount);
  EXPECT_EQ(received.back(), kCount - 1);
}

TEST(SpscRing, TwoThreadLifetimesWithDropOldest) {
  Tracked::reset_counts();
  {
    SpscRing<Tracked> ring(16);
    const std::vector<std::uint64_t> received = run_two_threads(ring, 200000);
    EXPECT_EQ(received.size() + ring.dropped(), 200000U);
  }
  EXPECT_EQ(Tracked::alive(), 0) << "constructed " << Tracked::constructed << ", destroyed "
                                 << Tracked::destroyed;
}

}  // namespace
}  // namespace mocapseg
