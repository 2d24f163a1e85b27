// A single-producer single-consumer lock-free ring, for handing frames from a live source's thread
// to the segmenter's: fixed power-of-two capacity allocated once, so neither side allocates or
// takes a lock per element.
//
// Layout as in rigtorp's SPSCQueue: the producer's tail and the consumer's head each sit on their
// own cache line, and each side keeps a private copy of the other's index, so it reads the shared
// one only when its copy says the ring is full (producer) or empty (consumer).
//
// drop_oldest needs the producer to take back a slot the consumer has not read yet, which indices
// alone cannot make safe: the consumer may be moving that very element out. So every slot also
// holds a sequence word, `position * 4 + state` (empty, full, busy). A slot's element is touched
// only by the side that moved the word from full to busy with a compare-exchange, or by the
// producer while the word says empty: no element is ever accessed by both threads at once. The
// position in the word tells the consumer that a slot was overwritten, and it skips it.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>

namespace mocapseg {

/// What push() does when the ring is full.
enum class OverflowPolicy {
  drop_oldest,  ///< the oldest unread element is discarded (the new one instead, if the
                ///< consumer is moving that very element out): never stalls the producer
  drop_newest,  ///< the new element is discarded
  block,        ///< the producer waits (yielding) until the consumer makes room (replay, files)
};

/// Not std::hardware_destructive_interference_size: its value follows -mtune, so a class laid
/// out with it in a header could differ between translation units (GCC warns, -Winterference-size)
/// and Clang 14's library lacks it. 64 bytes is the line of x86-64 and of most ARM64 cores.
inline constexpr std::size_t kCacheLineSize = 64;

/// Counters: pushed() counts every element handed to push() and every element try_push()
/// accepted; dropped() those discarded by the overflow policy. Once both threads are quiet,
/// popped + dropped() + elements still inside == pushed().
template <class T>
class SpscRing {
  static_assert(std::is_nothrow_destructible_v<T>, "elements are destroyed on the hot path");
  static_assert(sizeof(std::size_t) >= 8, "positions are 64-bit so that they never wrap");

 public:
  using value_type = T;

  /// Throws std::invalid_argument unless capacity is a power of two (positions map to slots by
  /// a mask, and wrap-around needs no division).
  explicit SpscRing(std::size_t capacity, OverflowPolicy policy = OverflowPolicy::drop_oldest)
      : capacity_(checked_capacity(capacity)),
        mask_(capacity - 1),
        policy_(policy),
        slots_(std::make_unique<Slot[]>(capacity)) {
    for (std::size_t i = 0; i < capacity_; ++i)
      slots_[i].sequence.store(word(i, kEmpty), std::memory_order_relaxed);
  }

  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  ~SpscRing() {
    for (std::size_t i = 0; i < capacity_; ++i)
      if (state(slots_[i].sequence.load(std::memory_order_relaxed)) == kFull) element(i)->~T();
  }

  // ---- producer thread only ----

  /// Enqueues when there is room; otherwise returns false and leaves `value` untouched, whatever
  /// the policy.
  template <class U>
  bool try_push(U&& value) {
    const std::size_t tail = producer_.tail.load(std::memory_order_relaxed);
    if (!has_room(tail)) return false;
    write(tail, std::forward<U>(value));
    count(producer_.pushed);
    return true;
  }

  /// Enqueues per the policy. Returns false when the policy discarded `value` itself
  /// (drop_newest, or drop_oldest while the consumer is moving the oldest element out).
  template <class U>
  bool push(U&& value) {
    count(producer_.pushed);
    const std::size_t tail = producer_.tail.load(std::memory_order_relaxed);
    if (has_room(tail)) {
      write(tail, std::forward<U>(value));
      return true;
    }
    switch (policy_) {
      case OverflowPolicy::drop_newest:
        count(producer_.dropped);
        return false;
      case OverflowPolicy::block:
        while (!has_room(tail)) std::this_thread::yield();
        write(tail, std::forward<U>(value));
        return true;
      case OverflowPolicy::drop_oldest:
        break;
    }
    return overwrite_oldest(tail, std::forward<U>(value));
  }

  // ---- consumer thread only ----

  /// Moves the oldest element into `out` (move assignment, so `out` can keep its buffers) and
  /// returns true, or returns false when the ring is empty.
  bool try_pop(T& out) {
    std::size_t head = consumer_.head.load(std::memory_order_relaxed);
    for (;;) {
      if (head == consumer_.tail_cache) {
        consumer_.tail_cache = producer_.tail.load(std::memory_order_acquire);
        if (head == consumer_.tail_cache) break;
      }
      Slot& slot = slots_[head & mask_];
      std::size_t sequence = slot.sequence.load(std::memory_order_acquire);
      if (sequence == word(head, kFull) &&
          slot.sequence.compare_exchange_strong(
              sequence, word(head, kBusy), std::memory_order_acquire, std::memory_order_acquire)) {
        T* source = element(head & mask_);
        try {
          out = std::move(*source);
        } catch (...) {
          slot.sequence.store(word(head, kFull), std::memory_order_release);
          throw;
        }
        source->~T();
        slot.sequence.store(word(head + capacity_, kEmpty), std::memory_order_release);
        consumer_.head.store(head + 1, std::memory_order_release);
        return true;
      }
      // A later position, or this one busy under the producer: the element was overwritten
      // (counted as dropped by the producer). So was every position before tail - capacity (the
      // producer has written the position a lap later into its slot): jump there rather than
      // step, or a consumer lapped by a fast producer would spend itself skipping.
      if (position(sequence) > head || sequence == word(head, kBusy)) {
        consumer_.tail_cache = producer_.tail.load(std::memory_order_acquire);
        head = std::max(head + 1, consumer_.tail_cache - capacity_);
        continue;
      }
      break;  // the producer is still writing this position
    }
    consumer_.head.store(head, std::memory_order_release);  // publishes any skipped positions
    return false;
  }

  // ---- any thread ----

  /// Elements inside, approximately (exact when both threads are quiet).
  [[nodiscard]] std::size_t size_approx() const {
    // Head first: it only grows, so the tail read after it is never behind it.
    const std::size_t head = consumer_.head.load(std::memory_order_acquire);
    const std::size_t tail = producer_.tail.load(std::memory_order_acquire);
    // Overwritten positions the consumer has not skipped yet are still counted between them.
    return tail - head < capacity_ ? tail - head : capacity_;
  }
  [[nodiscard]] std::size_t capacity() const { return capacity_; }
  [[nodiscard]] OverflowPolicy policy() const { return policy_; }
  [[nodiscard]] std::uint64_t pushed() const {
    return producer_.pushed.load(std::memory_order_relaxed);
  }
  [[nodiscard]] std::uint64_t dropped() const {
    return producer_.dropped.load(std::memory_order_relaxed);
  }

 private:
  static constexpr std::size_t kEmpty = 0;  // the producer may write `position` into the slot
  static constexpr std::size_t kFull = 1;   // holds the element of `position`
  static constexpr std::size_t kBusy = 2;   // one side is moving the element of `position`

  static constexpr std::size_t word(std::size_t position, std::size_t slot_state) {
    return position * 4 + slot_state;
  }
  static constexpr std::size_t position(std::size_t sequence) { return sequence / 4; }
  static constexpr std::size_t state(std::size_t sequence) { return sequence % 4; }

  // One line per slot: the consumer's compare-exchange on one slot would otherwise keep stealing
  // the line the producer is writing the next element into.
  struct alignas(kCacheLineSize) Slot {
    std::atomic<std::size_t> sequence{0};
    alignas(T) unsigned char storage[sizeof(T)];
  };

  // Each side's mutable state on a line of its own: a write by one side never invalidates the
  // line the other side reads on its fast path.
  struct alignas(kCacheLineSize) ProducerSide {
    std::atomic<std::size_t> tail{0};  // next position to write
    std::size_t head_cache = 0;        // the producer's copy of the consumer's head
    std::atomic<std::uint64_t> pushed{0};
    std::atomic<std::uint64_t> dropped{0};
  };
  struct alignas(kCacheLineSize) ConsumerSide {
    std::atomic<std::size_t> head{0};  // next position to read; all before it are done with
    std::size_t tail_cache = 0;        // the consumer's copy of the producer's tail
  };
  static_assert(sizeof(ProducerSide) == kCacheLineSize && sizeof(ConsumerSide) == kCacheLineSize,
                "each side's state fills exactly one cache line");
  static_assert(alignof(Slot) == kCacheLineSize && sizeof(Slot) % kCacheLineSize == 0,
                "slots never share a cache line");
  static_assert(std::atomic<std::size_t>::is_always_lock_free &&
                    std::atomic<std::uint64_t>::is_always_lock_free,
                "the ring must not fall back to locks");

  static std::size_t checked_capacity(std::size_t capacity) {
    if (capacity == 0 || (capacity & (capacity - 1)) != 0)
      throw std::invalid_argument("SpscRing capacity must be a power of two, got " +
                                  std::to_string(capacity));
    return capacity;
  }

  T* element(std::size_t slot) { return std::launder(reinterpret_cast<T*>(slots_[slot].storage)); }

  // Counters have one writer (the producer): a load and a store, no read-modify-write.
  static void count(std::atomic<std::uint64_t>& counter) {
    counter.store(counter.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }

  /// True when slot `tail` is free. The acquire load of head orders the consumer's destruction
  /// of the slot's previous element before the producer's reuse of it.
  bool has_room(std::size_t tail) {
    if (tail - producer_.head_cache < capacity_) return true;
    producer_.head_cache = consumer_.head.load(std::memory_order_acquire);
    return tail - producer_.head_cache < capacity_;
  }

  template <class U>
  void write(std::size_t tail, U&& value) {
    Slot& slot = slots_[tail & mask_];
    ::new (static_cast<void*>(slot.storage)) T(std::forward<U>(value));
    slot.sequence.store(word(tail, kFull), std::memory_order_release);
    producer_.tail.store(tail + 1, std::memory_order_release);
  }

  /// The ring is full, so slot `tail` holds position tail - capacity, the oldest unread element.
  template <class U>
  bool overwrite_oldest(std::size_t tail, U&& value) {
    Slot& slot = slots_[tail & mask_];
    const std::size_t oldest = tail - capacity_;
    std::size_t sequence = word(oldest, kFull);
    if (slot.sequence.compare_exchange_strong(
            sequence, word(oldest, kBusy), std::memory_order_acq_rel, std::memory_order_acquire)) {
      element(tail & mask_)->~T();
      count(producer_.dropped);
      try {
        ::new (static_cast<void*>(slot.storage)) T(std::forward<U>(value));
      } catch (...) {
        // The old element is gone either way; the slot waits, empty, for position `tail`.
        slot.sequence.store(word(tail, kEmpty), std::memory_order_release);
        throw;
      }
      slot.sequence.store(word(tail, kFull), std::memory_order_release);
      producer_.tail.store(tail + 1, std::memory_order_release);
      return true;
    }
    if (sequence == word(tail, kEmpty)) {  // the consumer emptied it since has_room() looked
      write(tail, std::forward<U>(value));
      return true;
    }
    // The consumer is moving the oldest element out right now. Waiting for it would stall the
    // producer on the consumer's scheduling, so the new element is the one dropped.
    count(producer_.dropped);
    return false;
  }

  const std::size_t capacity_;
  const std::size_t mask_;
  const OverflowPolicy policy_;
  const std::unique_ptr<Slot[]> slots_;
  ProducerSide producer_;
  ConsumerSide consumer_;
};

}  // namespace mocapseg
