// The offline double-feature segmenter (Peng & Liu 2013): features -> two CCFs -> coarse
// candidates -> confidence/pending regions -> GMM refinement -> segments.
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

#include "mocapseg/ccf.hpp"
#include "mocapseg/coarse.hpp"
#include "mocapseg/features.hpp"
#include "mocapseg/refine.hpp"
#include "mocapseg/regions.hpp"
#include "mocapseg/verify.hpp"

namespace mocapseg {

struct SegmenterParams {
  CcfParams ccf;
  CoarseParams coarse;
  RegionParams regions;
  RefineParams refine;
  VerifyParams verify;
};

/// Every parameter by name, as recorded in the output's "params".
[[nodiscard]] nlohmann::json to_json(const SegmenterParams& params);

struct Segmentation {
  int frames = 0;
  Ccf angle_ccf, distance_ccf;
  std::vector<Candidate> angle_candidates, distance_candidates;
  Regions regions;
  std::vector<int> boundaries;   ///< refined, ascending: first frame of each segment but the first
  std::vector<Interval> segments;
};

[[nodiscard]] Segmentation segment_take(const TakeFeatures& features, const SegmenterParams& params);

}  // namespace mocapseg
