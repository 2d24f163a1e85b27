// A fixed-capacity FIFO of the most recent per-frame values, for the streaming filters: all
// storage is allocated at construction, so the real-time loop never allocates.
#pragma once

#include <cassert>
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace mocapseg {

/// Holds the last `capacity` elements pushed; when full, a push destroys the oldest and appends.
/// Index 0 is the oldest. Besides the relative index, every element keeps its absolute index:
/// the number of pushes before it since construction (clear() does not reset that count, so a
/// frame number stays a frame number).
///
/// Slots are std::optional<T>: an element's lifetime is exactly its time in the buffer (an
/// overwritten or cleared element is destroyed then, not when its slot is next reused), which
/// matters for elements owning resources. T must be move-constructible.
template <class T>
class RingBuffer {
 public:
  using value_type = T;
  using size_type = std::size_t;

  /// Throws std::invalid_argument for capacity 0 (a push would have nowhere to go).
  explicit RingBuffer(size_type capacity) : slots_(checked_capacity(capacity)) {}

  RingBuffer(const RingBuffer&) = default;
  RingBuffer& operator=(const RingBuffer&) = default;
  /// A moved-from buffer is empty with capacity 0: only assign to it or destroy it.
  RingBuffer(RingBuffer&& other) noexcept
      : slots_(std::move(other.slots_)),
        head_(std::exchange(other.head_, 0)),
        size_(std::exchange(other.size_, 0)),
        total_(std::exchange(other.total_, 0)) {
    other.slots_.clear();
  }
  RingBuffer& operator=(RingBuffer&& other) noexcept {
    if (this != &other) {
      slots_ = std::move(other.slots_);
      other.slots_.clear();
      head_ = std::exchange(other.head_, 0);
      size_ = std::exchange(other.size_, 0);
      total_ = std::exchange(other.total_, 0);
    }
    return *this;
  }
  ~RingBuffer() = default;

  /// Appends; returns whether the oldest element was overwritten (destroyed) to make room.
  /// The new element is built before the oldest is destroyed, so `args` may refer to an element
  /// of this buffer, and a throwing constructor leaves the buffer unchanged.
  template <class... Args>
  bool emplace_back(Args&&... args) noexcept(
      std::is_nothrow_constructible_v<T, Args...> && std::is_nothrow_move_constructible_v<T>) {
    assert(!slots_.empty() && "push into a moved-from RingBuffer");
    if (size_ < slots_.size()) {
      slots_[physical(size_)].emplace(std::forward<Args>(args)...);
      ++size_;
      ++total_;
      return false;
    }
    T value(std::forward<Args>(args)...);
    // Drop the oldest first, so that a throwing move still leaves a consistent (shorter) buffer;
    // the freed slot is the one the new element then goes to.
    slots_[head_].reset();
    head_ = next(head_);
    --size_;
    slots_[physical(size_)].emplace(std::move(value));
    ++size_;
    ++total_;
    return true;
  }
  bool push_back(const T& value) noexcept(std::is_nothrow_copy_constructible_v<T> &&
                                          std::is_nothrow_move_constructible_v<T>) {
    return emplace_back(value);
  }
  bool push_back(T&& value) noexcept(std::is_nothrow_move_constructible_v<T>) {
    return emplace_back(std::move(value));
  }

  /// Destroys every element; capacity and total_pushed() are kept.
  void clear() noexcept {
    for (size_type i = 0; i < size_; ++i) slots_[physical(i)].reset();
    head_ = 0;
    size_ = 0;
  }

  [[nodiscard]] size_type size() const noexcept { return size_; }
  [[nodiscard]] size_type capacity() const noexcept { return slots_.size(); }
  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }
  [[nodiscard]] bool full() const noexcept { return size_ == slots_.size(); }

  /// i = 0 is the oldest element held; requires i < size().
  [[nodiscard]] T& operator[](size_type i) noexcept {
    assert(i < size_);
    return *slots_[physical(i)];
  }
  [[nodiscard]] const T& operator[](size_type i) const noexcept {
    assert(i < size_);
    return *slots_[physical(i)];
  }
  /// Oldest element; requires !empty().
  [[nodiscard]] T& front() noexcept { return (*this)[0]; }
  [[nodiscard]] const T& front() const noexcept { return (*this)[0]; }
  /// Newest element; requires !empty().
  [[nodiscard]] T& back() noexcept { return (*this)[size_ - 1]; }
  [[nodiscard]] const T& back() const noexcept { return (*this)[size_ - 1]; }

  /// Pushes since construction (including those since overwritten or cleared).
  [[nodiscard]] size_type total_pushed() const noexcept { return total_; }
  /// Absolute index of front(); equals total_pushed() when empty.
  [[nodiscard]] size_type first_absolute() const noexcept { return total_ - size_; }
  [[nodiscard]] bool holds_absolute(size_type n) const noexcept {
    return n >= first_absolute() && n < total_;
  }
  /// The element pushed n-th (0-based, counting since construction). Throws std::out_of_range
  /// naming n and the range held when it has been overwritten, cleared or not pushed yet.
  [[nodiscard]] T& at_absolute(size_type n) {
    check_absolute(n);
    return (*this)[n - first_absolute()];
  }
  [[nodiscard]] const T& at_absolute(size_type n) const {
    check_absolute(n);
    return (*this)[n - first_absolute()];
  }

 private:
  static size_type checked_capacity(size_type capacity) {
    if (capacity == 0) throw std::invalid_argument("RingBuffer capacity must be at least 1");
    return capacity;
  }
  // Callers pass i < capacity and head_ < capacity, so one conditional subtraction replaces a
  // division in the per-frame path.
  [[nodiscard]] size_type physical(size_type i) const noexcept {
    const size_type j = head_ + i;
    return j >= slots_.size() ? j - slots_.size() : j;
  }
  [[nodiscard]] size_type next(size_type j) const noexcept {
    return j + 1 == slots_.size() ? 0 : j + 1;
  }
  void check_absolute(size_type n) const {
    if (!holds_absolute(n))
      throw std::out_of_range("RingBuffer::at_absolute: element " + std::to_string(n) +
                              " is not held (holding [" + std::to_string(first_absolute()) + ", " +
                              std::to_string(total_) + "))");
  }

  std::vector<std::optional<T>> slots_;  // sized once; never resized
  size_type head_ = 0;                   // slot of the oldest element
  size_type size_ = 0;
  size_type total_ = 0;
};

}  // namespace mocapseg
