// Mean and covariance of the last W feature rows, updated per frame in O(D^2): the input of the
// streaming PPCA refit (fit_ppca(mean, covariance, ...)).
#pragma once

#include <Eigen/Dense>
#include <cstddef>
#include <stdexcept>

#include "mocapseg/ring_buffer.hpp"

namespace mocapseg {

/// Sliding-window moments of D-dimensional rows. Running sums would drift (each push adds and
/// removes a rank-1 term, so rounding accumulates without bound) and would cancel badly when the
/// data sit far from 0 (features ~1e3 with a spread ~1): so the sums are kept relative to a shift
/// close to the data, and every `recompute_every` pushes they are recomputed exactly, two-pass,
/// from the rows held, with the window mean as the new shift. Amortised cost per push:
/// O(D^2 (1 + W / recompute_every)). Nothing is allocated after construction.
template <int D>
class SlidingMoments {
  static_assert(D > 0, "SlidingMoments needs at least one dimension");

 public:
  using Vector = Eigen::Matrix<double, D, 1>;
  using Matrix = Eigen::Matrix<double, D, D>;

  /// Recomputes once per window length: amortised cost twice that of the running update alone.
  explicit SlidingMoments(std::size_t window) : SlidingMoments(window, window) {}
  /// Throws std::invalid_argument when window or recompute_every is 0.
  SlidingMoments(std::size_t window, std::size_t recompute_every)
      : rows_(window), recompute_every_(checked_period(recompute_every)) {}

  /// Adds a row (any Eigen row or column vector of D coefficients); once W rows are held the
  /// oldest leaves the window.
  template <class Derived>
  void push(const Eigen::MatrixBase<Derived>& row) noexcept {
    static_assert(Derived::IsVectorAtCompileTime && Derived::SizeAtCompileTime == D,
                  "SlidingMoments<D>::push takes a vector of D coefficients");
    Vector x;
    if constexpr (Derived::ColsAtCompileTime == 1) {
      x = row;
    } else {
      x = row.transpose();
    }
    push_vector(x);
  }

  /// Forgets every row (the window restarts empty); the capacity is kept.
  void clear() noexcept {
    rows_.clear();
    shift_.setZero();
    sum_.setZero();
    scatter_.setZero();
    since_recompute_ = 0;
  }

  /// Rows currently in the window: min(pushes, W).
  [[nodiscard]] std::size_t count() const noexcept { return rows_.size(); }
  [[nodiscard]] bool full() const noexcept { return rows_.full(); }
  /// The rows held, oldest first (absolute indices count pushes since construction).
  [[nodiscard]] const RingBuffer<Vector>& rows() const noexcept { return rows_; }

  /// Mean of the rows held; zero when empty.
  [[nodiscard]] Vector mean() const noexcept {
    if (rows_.empty()) return Vector::Zero();
    return shift_ + sum_ / static_cast<double>(rows_.size());
  }
  /// Population covariance (scatter divided by the count, as fit_ppca's scatter / m); zero when
  /// empty.
  [[nodiscard]] Matrix covariance() const noexcept {
    if (rows_.empty()) return Matrix::Zero();
    const double n = static_cast<double>(rows_.size());
    const Vector offset = sum_ / n;  // mean - shift: small, so the subtraction cancels little
    return scatter_ / n - offset * offset.transpose();
  }

 private:
  static std::size_t checked_period(std::size_t recompute_every) {
    if (recompute_every == 0)
      throw std::invalid_argument("SlidingMoments recompute_every must be at least 1");
    return recompute_every;
  }

  void push_vector(const Vector& x) noexcept {
    if (rows_.empty()) {
      // Until the first recompute the first row is the shift: it is close to the data.
      shift_ = x;
      sum_.setZero();
      scatter_.setZero();
    }
    if (rows_.full()) {
      const Vector leaving = rows_.front() - shift_;
      sum_ -= leaving;
      scatter_.noalias() -= leaving * leaving.transpose();
    }
    const Vector entering = x - shift_;
    sum_ += entering;
    scatter_.noalias() += entering * entering.transpose();
    rows_.push_back(x);
    if (++since_recompute_ >= recompute_every_) recompute();
  }

  // Two passes over the ring: the mean becomes the shift, then the sums of the centred rows.
  void recompute() noexcept {
    Vector total = Vector::Zero();
    for (std::size_t i = 0; i < rows_.size(); ++i) total += rows_[i];
    shift_ = total / static_cast<double>(rows_.size());
    sum_.setZero();
    scatter_.setZero();
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      const Vector centred = rows_[i] - shift_;
      sum_ += centred;
      scatter_.noalias() += centred * centred.transpose();
    }
    since_recompute_ = 0;
  }

  RingBuffer<Vector> rows_;
  std::size_t recompute_every_;
  std::size_t since_recompute_ = 0;
  Vector shift_ = Vector::Zero();
  Vector sum_ = Vector::Zero();      // sum of (row - shift_)
  Matrix scatter_ = Matrix::Zero();  // sum of (row - shift_)(row - shift_)^T
};

}  // namespace mocapseg
