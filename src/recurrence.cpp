#include "mocapseg/recurrence.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace mocapseg {

namespace {

RecurrenceParams checked(const RecurrenceParams& params) {
  if (params.step < 1 || params.before < 2 * params.step || params.after < 2 * params.step ||
      params.exclusion < 0 || !(params.path_exclusion >= 0) || std::isinf(params.path_exclusion))
    throw std::invalid_argument(
        "recurrence: the windows before and after (--before, --after) need 2 samples of "
        "--sample-step each, and --exclusion and --path-exclusion must be 0 or more and finite; "
        "at the take's rate they are before " + std::to_string(params.before) + ", after " +
        std::to_string(params.after) + ", step " + std::to_string(params.step) +
        " frames, path exclusion " + std::to_string(params.path_exclusion) +
        " (is the frame rate right?)");
  // The detector keeps the distance between every two samples its windows hold.
  constexpr int kMaxSamples = 4096;
  if (const int samples = (params.before + params.after) / params.step; samples > kMaxSamples)
    throw std::invalid_argument(
        "recurrence: the windows before and after (--before, --after) hold " +
        std::to_string(samples) + " samples of --sample-step together, more than the " +
        std::to_string(kMaxSamples) + " whose pairwise distances it keeps");
  return params;
}

}  // namespace

RecurrenceDetector::RecurrenceDetector(const RecurrenceParams& params)
    : params_(checked(params)),
      before_samples_(params_.before / params_.step),
      after_samples_(params_.after / params_.step),
      exclusion_samples_(params_.exclusion / params_.step),
      min_samples_(std::max(2, after_samples_ / 2)),
      capacity_(before_samples_ + after_samples_),
      poses_(static_cast<std::size_t>(capacity_)),
      path_(static_cast<std::size_t>(capacity_)),
      distance_(capacity_, capacity_),
      mirror_(mirror_permutation()) {}

std::optional<RecurrenceDetector::Score> RecurrenceDetector::push(const FeatureRow& angles,
                                                                  const FeatureRow& distances) {
  const int frame = frames_++;
  if (frame % params_.step != 0) return std::nullopt;
  PoseRow pose;
  pose << angles, distances;
  add_sample(pose);
  const int sample = samples_ - after_samples_;  // its window B has just filled
  if (sample < min_samples_) return std::nullopt;
  const std::optional<double> value = score_at(sample, after_samples_);
  if (!value) return std::nullopt;
  return Score{sample * params_.step, *value};
}

std::vector<RecurrenceDetector::Score> RecurrenceDetector::finish() {
  std::vector<Score> scores;
  for (int sample = std::max(min_samples_, samples_ - after_samples_ + 1);
       sample + min_samples_ <= samples_; ++sample)
    if (const auto value = score_at(sample, samples_ - sample))
      scores.push_back({sample * params_.step, *value});
  return scores;
}

void RecurrenceDetector::add_sample(const PoseRow& pose) {
  const int newest = samples_++;
  const int s = slot(newest);
  if (newest == 0) {
    path_[0] = 0.0;
  } else {
    const auto previous = static_cast<std::size_t>(slot(newest - 1));
    path_[static_cast<std::size_t>(s)] = path_[previous] + (pose - poses_[previous]).norm();
  }
  poses_[static_cast<std::size_t>(s)] = pose;
  PoseRow mirrored;
  for (int d = 0; d < 2 * kFeatureDims; ++d) mirrored[d] = pose[mirror_[static_cast<std::size_t>(d)]];
  const int oldest = std::max(0, newest - capacity_ + 1);
  for (int other = oldest; other <= newest; ++other) {
    const int o = slot(other);
    const PoseRow& x = poses_[static_cast<std::size_t>(o)];
    double d = (x - pose).norm();
    // |x - P y| = |P x - y| for the mirror permutation P, so the matrix stays symmetric.
    if (params_.mirror) d = std::min(d, (x - mirrored).norm());
    distance_(s, o) = distance_(o, s) = d;
  }
}

bool RecurrenceDetector::same_moment(int a, double path_at_a, int b) const {
  return std::abs(a - b) <= exclusion_samples_ ||
         std::abs(path_at_a - path_[static_cast<std::size_t>(slot(b))]) < params_.path_exclusion;
}

double RecurrenceDetector::mean_nearest(int first_a, int count_a, int first_b, int count_b,
                                        bool within) const {
  double sum = 0;
  int counted = 0;
  for (int a = first_a; a < first_a + count_a; ++a) {
    // The inner loop is the detector's cost: what depends on `a` alone is read once.
    const int slot_a = slot(a);
    const double path_at_a = path_[static_cast<std::size_t>(slot_a)];
    double nearest = std::numeric_limits<double>::infinity();
    for (int b = first_b; b < first_b + count_b; ++b)
      if (!within || !same_moment(a, path_at_a, b))
        nearest = std::min(nearest, distance_(slot_a, slot(b)));
    if (nearest < std::numeric_limits<double>::infinity()) {
      sum += nearest;
      ++counted;
    }
  }
  return counted > 0 ? sum / counted : 0.0;
}

std::optional<double> RecurrenceDetector::score_at(int sample, int samples_after) const {
  const int first_a = std::max({0, sample - before_samples_, samples_ - capacity_});
  const int count_a = sample - first_a;
  const int count_b = std::min(samples_after, samples_ - sample);
  if (count_a < min_samples_ || count_b < min_samples_) return std::nullopt;
  const double across = mean_nearest(sample, count_b, first_a, count_a, false) +
                        mean_nearest(first_a, count_a, sample, count_b, false);
  const double within = mean_nearest(first_a, count_a, first_a, count_a, true) +
                        mean_nearest(sample, count_b, sample, count_b, true);
  // A take that holds perfectly still has no spread to compare with: no change there.
  if (!(within > 0)) return std::nullopt;
  return across / within;
}

Eigen::VectorXd recurrence_score(const TakeFeatures& features, const RecurrenceParams& params) {
  RecurrenceDetector detector(params);
  return detector_curve(detector, features, params.step);
}

}  // namespace mocapseg
