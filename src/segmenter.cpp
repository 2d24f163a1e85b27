#include "mocapseg/segmenter.hpp"

#include <algorithm>
#include <stdexcept>

namespace mocapseg {

Method parse_method(const std::string& name) {
  if (name == "paper") return Method::paper;
  if (name == "divergence") return Method::divergence;
  throw std::invalid_argument("unknown method '" + name + "' (paper, divergence)");
}

std::string to_string(Method method) {
  return method == Method::paper ? "paper" : "divergence";
}

nlohmann::json to_json(const SegmenterParams& p) {
  return {
      {"method", to_string(p.method)},
      {"window", p.divergence.window},
      {"threshold", p.divergence.threshold},
      {"shrinkage", p.divergence.shrinkage},
      {"q", p.ccf.ppca.q},
      {"scatter_over_frames", p.ccf.ppca.scatter_over_frames},
      {"sigma", p.ccf.sigma},
      {"tval", p.coarse.tval},
      {"run_test", to_string(p.coarse.test)},
      {"min_segment", p.coarse.min_segment},
      {"hysteresis", p.coarse.hysteresis},
      {"pair_gap", p.regions.pair_gap},
      {"keep_unpaired", p.regions.keep_unpaired},
      {"refine", to_string(p.refine.mode)},
      {"components", p.refine.gmm.components},
      {"gmm_iterations", p.refine.gmm.max_iterations},
      {"gmm_tolerance", p.refine.gmm.tolerance},
      {"covariance_floor", p.refine.gmm.covariance_floor},
      {"seed", p.refine.gmm.seed},
      {"gmm_context", p.refine.context},
      {"min_divergence", p.verify.min_divergence},
  };
}

namespace {

/// Pairing the two feature sets' boundaries can leave segments shorter than min_segment (a change
/// each set places differently): they merge like the per-CCF ones, judged on both CCFs' mean level.
std::vector<int> merge_short_segments(const Segmentation& result, int min_segment) {
  std::vector<Candidate> candidates;
  for (int b : result.boundaries) candidates.push_back({b, {b, b}});
  const Eigen::VectorXd level = (result.angle_ccf.normalised + result.distance_ccf.normalised) / 2;
  std::vector<int> kept;
  for (const Candidate& c : enforce_min_segment(std::move(candidates), level, min_segment))
    kept.push_back(c.frame);
  return kept;
}

}  // namespace

Segmentation segment_take(const TakeFeatures& features, const SegmenterParams& params) {
  Segmentation result;
  result.frames = features.frames();
  result.angle_ccf = compute_ccf(features.angles, params.ccf);
  result.distance_ccf = compute_ccf(features.distances, params.ccf);
  if (params.method == Method::paper) {
    result.angle_candidates = coarse_segment(result.angle_ccf.normalised, params.coarse);
    result.distance_candidates = coarse_segment(result.distance_ccf.normalised, params.coarse);
    result.regions = build_regions(result.angle_candidates, result.distance_candidates,
                                   result.frames, params.regions);
  } else {
    result.score = divergence_score(features, params.divergence);
    result.threshold = params.divergence.threshold;
    result.angle_candidates = result.distance_candidates =
        score_peaks(result.score, params.divergence.threshold, params.coarse.min_segment,
                    params.divergence.window);
    result.regions = build_fused_regions(result.angle_candidates, result.frames);
  }
  result.boundaries = refine_boundaries(features, result.regions, params.refine);
  std::sort(result.boundaries.begin(), result.boundaries.end());
  result.boundaries = merge_short_segments(result, params.coarse.min_segment);
  result.boundaries = merge_similar_segments(features, std::move(result.boundaries), params.verify,
                                             params.refine.gmm);
  result.segments = segments_from_boundaries(result.boundaries, result.frames);
  result.boundaries = boundaries_from_segments(result.segments);
  return result;
}

}  // namespace mocapseg
