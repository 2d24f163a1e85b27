#include "mocapseg/regions.hpp"

#include <algorithm>
#include <cstdlib>
#include <tuple>

namespace mocapseg {

std::vector<std::pair<int, int>> match_nearest(const std::vector<int>& a, const std::vector<int>& b,
                                               int tolerance) {
  std::vector<std::tuple<int, int, int>> close;  // distance, i, j
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j)
      if (std::abs(a[i] - b[j]) <= tolerance)
        close.emplace_back(std::abs(a[i] - b[j]), static_cast<int>(i), static_cast<int>(j));
  std::sort(close.begin(), close.end());
  std::vector<std::pair<int, int>> pairs;
  for (const auto& [distance, i, j] : close) {
    const bool conflicts = std::any_of(pairs.begin(), pairs.end(), [&](const auto& p) {
      return p.first == i || p.second == j || (p.first < i) != (p.second < j);
    });
    if (!conflicts) pairs.emplace_back(i, j);
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

namespace {

std::vector<int> frames_of(const std::vector<Candidate>& candidates) {
  std::vector<int> frames;
  for (const Candidate& c : candidates) frames.push_back(c.frame);
  return frames;
}

}  // namespace

PendingRegion paired_region(const Candidate& a, const Candidate& d) {
  const int low = std::min(a.frame, d.frame), high = std::max(a.frame, d.frame);
  Interval span{low, std::max(low, high - 1)};
  const Interval overlap{std::max(a.window.start, d.window.start),
                         std::min(a.window.end, d.window.end)};
  if (!overlap.empty()) span = {std::min(span.start, overlap.start), std::max(span.end, overlap.end)};
  return {span, low + (high - low) / 2, true, true};
}

void separate_neighbours(PendingRegion& left, PendingRegion& right) {
  if (right.frames.start > left.frames.end + 1) return;
  const int middle = (left.provisional + right.provisional) / 2;
  left.frames.end = std::min(left.frames.end, middle - 1);
  right.frames.start = std::max(right.frames.start, middle + 1);
}

namespace {

/// Clips neighbouring pending regions apart (separate_neighbours) and to the take, so every
/// confidence region keeps at least one frame.
void separate(std::vector<PendingRegion>& pending, int frames) {
  for (std::size_t k = 0; k < pending.size(); ++k) {
    Interval& region = pending[k].frames;
    region.start = std::max(region.start, 1);
    region.end = std::min(region.end, frames - 2);
    if (k + 1 < pending.size()) separate_neighbours(pending[k], pending[k + 1]);
    pending[k].provisional = std::clamp(pending[k].provisional, region.start, region.end + 1);
  }
}

}  // namespace

Regions regions_around(std::vector<PendingRegion> pending, int frames) {
  std::sort(pending.begin(), pending.end(), [](const PendingRegion& x, const PendingRegion& y) {
    return x.provisional < y.provisional;
  });
  separate(pending, frames);
  Regions regions;
  int start = 0;
  for (const PendingRegion& p : pending) {
    regions.confidence.push_back({start, p.frames.start - 1});
    start = p.frames.end + 1;
  }
  regions.confidence.push_back({start, frames - 1});
  regions.pending = std::move(pending);
  return regions;
}

Regions build_fused_regions(const std::vector<Candidate>& candidates, int frames) {
  std::vector<PendingRegion> pending;
  for (const Candidate& c : candidates) pending.push_back({c.window, c.frame, true, true});
  return regions_around(std::move(pending), frames);
}

Regions build_regions(const std::vector<Candidate>& angle, const std::vector<Candidate>& distance,
                      int frames, const RegionParams& params) {
  const auto pairs = match_nearest(frames_of(angle), frames_of(distance), params.pair_gap);
  std::vector<bool> angle_used(angle.size()), distance_used(distance.size());
  std::vector<PendingRegion> pending;
  for (const auto& [i, j] : pairs) {
    pending.push_back(paired_region(angle[static_cast<std::size_t>(i)],
                                    distance[static_cast<std::size_t>(j)]));
    angle_used[static_cast<std::size_t>(i)] = distance_used[static_cast<std::size_t>(j)] = true;
  }
  for (std::size_t i = 0; i < angle.size() && params.keep_unpaired; ++i)
    if (!angle_used[i]) pending.push_back({angle[i].window, angle[i].frame, true, false});
  for (std::size_t j = 0; j < distance.size() && params.keep_unpaired; ++j)
    if (!distance_used[j]) pending.push_back({distance[j].window, distance[j].frame, false, true});
  return regions_around(std::move(pending), frames);
}

}  // namespace mocapseg
