#include "mocapseg/segmenter.hpp"

#include <algorithm>
#include <stdexcept>

#include "mocapseg/score_peaks.hpp"
#include "mocapseg/streaming.hpp"

namespace mocapseg {

Method parse_method(const std::string& name) {
  if (name == "paper" || name == "double") return Method::paper;
  if (name == "paper-whole-take") return Method::paper_whole_take;
  if (name == "divergence") return Method::divergence;
  if (name == "recurrence") return Method::recurrence;
  if (name == "pca") return Method::pca;
  if (name == "ppca") return Method::ppca;
  throw std::invalid_argument("unknown method '" + name +
                              "' (paper or double, paper-whole-take, divergence, recurrence, pca, "
                              "ppca)");
}

std::string to_string(Method method) {
  switch (method) {
    case Method::paper: return "paper";
    case Method::paper_whole_take: return "paper-whole-take";
    case Method::divergence: return "divergence";
    case Method::recurrence: return "recurrence";
    case Method::pca: return "pca";
    case Method::ppca: return "ppca";
  }
  return "unknown";
}

SegmenterParams at_frame_rate(SegmenterParams p, double fps) {
  check_frame_rate(fps);
  const auto scale = [fps](int& frames) {
    require_duration(frames);
    frames = frames_at_rate(frames, fps);
  };
  require_duration(p.ccf.sigma);
  p.ccf.sigma *= fps / kCmuFps;
  for (int* frames : {&p.ccf.ppca_window, &p.ccf.resolve_every, &p.ccf.normalise_window})
    scale(*frames);
  scale(p.divergence.window);
  for (int* frames : {&p.recurrence.before, &p.recurrence.after, &p.recurrence.step,
                      &p.recurrence.exclusion, &p.recurrence.pending, &p.recurrence.pending_before,
                      &p.recurrence.confirmation})
    scale(*frames);
  scale(p.coarse.min_segment);
  scale(p.regions.pair_gap);
  scale(p.refine.context);
  scale(p.refine.motion_lag);
  scale(p.verify.sample_step);
  for (int* frames : {&p.pca.initial_frames, &p.pca.lag, &p.pca.first_test,
                      &p.ppca.initial_frames, &p.ppca.window, &p.ppca.step})
    scale(*frames);
  return p;
}

nlohmann::json to_json(const SegmenterParams& p) {
  return {
      {"method", to_string(p.method)},
      {"window", p.divergence.window},
      {"threshold", p.divergence.threshold},
      {"shrinkage", p.divergence.shrinkage},
      {"recurrence_before", p.recurrence.before},
      {"recurrence_after", p.recurrence.after},
      {"recurrence_step", p.recurrence.step},
      {"recurrence_exclusion", p.recurrence.exclusion},
      {"recurrence_path_exclusion", p.recurrence.path_exclusion},
      {"recurrence_mirror", p.recurrence.mirror},
      {"recurrence_threshold", p.recurrence.threshold},
      {"recurrence_pending", p.recurrence.pending},
      {"recurrence_pending_before", p.recurrence.pending_before},
      {"recurrence_confirmation", p.recurrence.confirmation},
      {"q", p.ccf.ppca.q},
      {"scatter_over_frames", p.ccf.ppca.scatter_over_frames},
      {"sigma", p.ccf.sigma},
      {"ccf_ppca_window", p.ccf.ppca_window},
      {"resolve_every", p.ccf.resolve_every},
      {"normalise_window", p.ccf.normalise_window},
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
      {"split_motion_lag", p.refine.motion_lag},
      {"split_motion_weight", p.refine.motion_weight},
      {"min_divergence", p.verify.min_divergence},
      {"divergence_sample_step", p.verify.sample_step},
      {"divergence_covariance_floor", p.verify.covariance_floor},
      {"min_novelty", p.verify.min_novelty},
      {"pca_initial_frames", p.pca.initial_frames},
      {"pca_tau", p.pca.tau},
      {"pca_lag", p.pca.lag},
      {"pca_k_sigma", p.pca.k_sigma},
      {"pca_first_test", p.pca.first_test},
      {"ppca_initial_frames", p.ppca.initial_frames},
      {"ppca_window", p.ppca.window},
      {"ppca_step", p.ppca.step},
      {"ppca_tau", p.ppca.tau},
      {"ppca_peak_fraction", p.ppca.peak_fraction},
      {"ppca_min_rise_per_dim", p.ppca.min_rise_per_dim},
  };
}

double score_threshold(const SegmenterParams& params) {
  return params.method == Method::recurrence ? params.recurrence.threshold
                                             : params.divergence.threshold;
}

ScorePeakPicker score_peak_picker(const SegmenterParams& params) {
  const bool recurrence = params.method == Method::recurrence;
  return {score_threshold(params), params.coarse.min_segment,
          recurrence ? params.recurrence.pending : params.divergence.window,
          recurrence ? params.recurrence.confirmation : 0,
          recurrence && params.recurrence.pending_before > 0 ? params.recurrence.pending_before : -1};
}

std::string score_label(Method method) {
  return method == Method::recurrence ? "recurrence score (across / within nearest-pose distance)"
                                      : "divergence score (nats/dim)";
}

namespace {

Segmentation segment_barbic(const TakeFeatures& features, const SegmenterParams& params) {
  Segmentation result;
  result.frames = features.frames();
  result.boundaries = params.method == Method::pca ? pca_cuts(features.rotations, params.pca)
                                                   : ppca_cuts(features.rotations, params.ppca);
  result.segments = segments_from_boundaries(result.boundaries, result.frames);
  return result;
}

/// The paper's detector offline: its stream with the stream's defaults (S and L a minimum
/// segment), fed the take's features, run to the end, with a history that holds the whole take.
Segmentation segment_by_stream(const TakeFeatures& features, const SegmenterParams& params) {
  if (params.refine.context <= 0)
    throw std::invalid_argument("--method paper runs its stream, whose refinement needs a "
                                "bounded context (--gmm-context above 0); whole confidence "
                                "regions: --method paper-whole-take");
  StreamParams stream;
  stream.segmenter = params;
  stream.history = std::max(features.frames(), minimum_history(stream));
  StreamingSegmenter segmenter(stream);
  for (int t = 0; t < features.frames(); ++t)
    (void)segmenter.push_features(features.angles.row(t), features.distances.row(t), 0.0);
  (void)segmenter.finish();
  return segmenter.segmentation();
}

}  // namespace

Segmentation detect_changes(const TakeFeatures& features, const SegmenterParams& params) {
  if (params.method == Method::pca || params.method == Method::ppca)
    throw std::invalid_argument("detect_changes: method '" + to_string(params.method) +
                                "' has no separate detection stage");
  if (params.method == Method::paper) return segment_by_stream(features, params);
  Segmentation result;
  result.frames = features.frames();
  result.angle_ccf = compute_ccf(features.angles, params.ccf);
  result.distance_ccf = compute_ccf(features.distances, params.ccf);
  if (params.method == Method::paper_whole_take) {
    result.angle_candidates = coarse_segment(result.angle_ccf.normalised, params.coarse);
    result.distance_candidates = coarse_segment(result.distance_ccf.normalised, params.coarse);
    result.regions = build_regions(result.angle_candidates, result.distance_candidates,
                                   result.frames, params.regions);
  } else {
    const bool recurrence = params.method == Method::recurrence;
    result.score = recurrence ? recurrence_score(features, params.recurrence)
                              : divergence_score(features, params.divergence);
    result.threshold = score_threshold(params);
    result.angle_candidates = result.distance_candidates =
        score_peaks(result.score, score_peak_picker(params));
    result.regions = build_fused_regions(result.angle_candidates, result.frames);
  }
  return result;
}

Eigen::MatrixXd short_segment_signal(Method method, const TakeFeatures& features,
                                     const Eigen::VectorXd& ccf_level) {
  return method == Method::paper || method == Method::paper_whole_take
             ? Eigen::MatrixXd(ccf_level)
             : poses_of(features);
}

std::vector<int> check_whole_segments(std::vector<int> boundaries, const TakeFeatures& features,
                                      const Eigen::MatrixXd& short_segment,
                                      const Eigen::VectorXd& novelty,
                                      const SegmenterParams& params) {
  // Refinement can leave segments shorter than min_segment (pairing, or two boundaries placed
  // close): they merge like the per-CCF ones.
  if (short_segment.rows() > 0)
    boundaries = enforce_min_segment(boundaries, short_segment, params.coarse.min_segment);
  if (params.verify.min_novelty > 0)
    boundaries = keep_where_score_reaches(novelty, boundaries, params.verify.min_novelty,
                                          params.recurrence.pending);
  return merge_similar_segments(features, std::move(boundaries), params.verify,
                                params.refine.gmm);
}

Segmentation segment_take(const TakeFeatures& features, const SegmenterParams& params) {
  if (params.method == Method::pca || params.method == Method::ppca)
    return segment_barbic(features, params);
  if (params.method == Method::paper) return segment_by_stream(features, params);
  Segmentation result = detect_changes(features, params);
  // Each boundary is verified on the frames that refined it, as the stream does when it refines
  // it, before the steps that see whole segments.
  result.boundaries = keep_distinct_neighbourhoods(
      features, result.regions, refine_boundaries(features, result.regions, params.refine),
      params.refine.context, params.verify, params.refine.gmm);
  std::sort(result.boundaries.begin(), result.boundaries.end());
  // The boundary test's recurrence score: the detector's own, or computed for the test alone.
  const Eigen::VectorXd novelty =
      params.verify.min_novelty > 0
          ? (params.method == Method::recurrence ? result.score
                                                 : recurrence_score(features, params.recurrence))
          : Eigen::VectorXd();
  result.boundaries = check_whole_segments(
      std::move(result.boundaries), features,
      short_segment_signal(params.method, features,
                           (result.angle_ccf.normalised + result.distance_ccf.normalised) / 2),
      novelty, params);
  result.segments = segments_from_boundaries(result.boundaries, result.frames);
  result.boundaries = boundaries_from_segments(result.segments);
  return result;
}

}  // namespace mocapseg
