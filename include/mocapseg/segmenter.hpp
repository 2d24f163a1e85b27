// The offline double-feature segmenter (Peng & Liu 2013): features -> a change detector (two
// CCFs and their coarse candidates, or a scale-free score) -> confidence/pending regions ->
// refinement -> verification -> segments. With the paper's detector as a stream (Method::paper)
// the whole chain is the streaming segmenter run to the take's end. Barbic et al.'s PCA and
// PPCA segmenters (barbic.hpp) are the alternatives it is compared against.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mocapseg/barbic.hpp"
#include "mocapseg/ccf.hpp"
#include "mocapseg/coarse.hpp"
#include "mocapseg/divergence.hpp"
#include "mocapseg/features.hpp"
#include "mocapseg/recurrence.hpp"
#include "mocapseg/refine.hpp"
#include "mocapseg/regions.hpp"
#include "mocapseg/verify.hpp"

namespace mocapseg {

/// The change detector that proposes boundaries; everything after it (regions, refinement,
/// verification) is shared, by the offline chain and the stream.
enum class Method {
  /// The paper's CCF + coarse segmentation per feature set, then paired, as a stream: sliding
  /// PPCA and [0, 180] range (CcfParams), look-ahead 3 sigma plus an extremum; offline is the
  /// stream run to the take's end (StreamingSegmenter)
  paper,
  /// The same steps each over the whole take, as the paper prints them (look-ahead: the whole
  /// take; offline only, the literal reference)
  paper_whole_take,
  divergence,  ///< two-window KL divergence on both feature sets (look-ahead: one window)
  recurrence,  ///< do the poses after a frame recur before it (look-ahead: the `after` window)
  pca,         ///< Barbic et al.'s PCA-SVD on joint quaternions instead of the whole pipeline
  ppca,        ///< Barbic et al.'s PPCA on joint quaternions instead of the whole pipeline
};
/// Accepts every to_string name ("paper-whole-take" for paper_whole_take), and "double" (the
/// paper's own name for its method) for paper.
[[nodiscard]] Method parse_method(const std::string& name);
[[nodiscard]] std::string to_string(Method method);

struct SegmenterParams {
  Method method = Method::recurrence;
  CcfParams ccf;
  DivergenceParams divergence;
  RecurrenceParams recurrence;
  CoarseParams coarse;
  RegionParams regions;
  RefineParams refine;
  VerifyParams verify;
  BarbicPcaParams pca;
  BarbicPpcaParams ppca;
};

/// Every parameter by name, as recorded in the output's "params".
[[nodiscard]] nlohmann::json to_json(const SegmenterParams& params);

/// The parameters for a take captured at `fps`: each frame count (windows, lengths, sample
/// steps, smoothing width), which names a duration in 120-fps frames, becomes that duration in
/// the take's frames (frames_at_rate). Thresholds, counts and the rest are rate-free and kept.
/// The segmenter's functions take the result: they count the take's own frames.
[[nodiscard]] SegmenterParams at_frame_rate(SegmenterParams params, double fps);

/// The peak picker of a scale-free detector (recurrence, divergence), for offline and
/// streaming alike: its threshold, min_segment apart, pending regions reaching at most
/// `recurrence.pending` frames after the peak and `recurrence.pending_before` before it (0:
/// `pending`) (recurrence), or `divergence.window` frames either side (divergence), confirmed
/// for the stream after `recurrence.confirmation` (recurrence) or min_segment - 1 frames
/// (divergence).
[[nodiscard]] ScorePeakPicker score_peak_picker(const SegmenterParams& params);

/// The peak threshold of a scale-free detector (recurrence, divergence) on its score.
[[nodiscard]] double score_threshold(const SegmenterParams& params);

/// The score of a scale-free detector by name and unit, for plots and live views.
[[nodiscard]] std::string score_label(Method method);

struct Segmentation {
  int frames = 0;
  Ccf angle_ccf, distance_ccf;
  std::vector<Candidate> angle_candidates, distance_candidates;
  Eigen::VectorXd score;         ///< the detector's score per frame (paper: empty, the CCFs are it)
  double threshold = 0;          ///< the detector's threshold on `score`
  Regions regions;
  std::vector<int> boundaries;   ///< refined, ascending: first frame of each segment but the first
  std::vector<Interval> segments;
};

/// What a segment shorter than min_segment after refinement is compared by, to merge it into the
/// nearer neighbour (enforce_min_segment). The paper's detector: both CCFs' mean level
/// (`ccf_level`, their [0, 180] values averaged), as its coarse segmentation does. The scale-free
/// detectors: the mean pose (poses_of), which needs no step over the whole take, so that the
/// stream, whose CCF levels are its own window's, makes the offline choice.
[[nodiscard]] Eigen::MatrixXd short_segment_signal(Method method, const TakeFeatures& features,
                                                   const Eigen::VectorXd& ccf_level);

/// The checks on whole segments that end the segmentation, offline's and the stream's at the
/// take's end alike, so that both keep the same boundaries. In order: the minimum segment
/// (enforce_min_segment by `short_segment`, a short_segment_signal; skipped when it has no rows,
/// as the stream's when its history has lost the take's first frame and with it the first
/// segment's length), the recurrence test (keep_where_score_reaches on `novelty`, the recurrence
/// score per frame, when verify.min_novelty > 0; else it may be empty) and the GMM merge
/// (merge_similar_segments). `boundaries` are ascending; they and both signals' rows count
/// `features`' frames.
[[nodiscard]] std::vector<int> check_whole_segments(std::vector<int> boundaries,
                                                    const TakeFeatures& features,
                                                    const Eigen::MatrixXd& short_segment,
                                                    const Eigen::VectorXd& novelty,
                                                    const SegmenterParams& params);

/// Methods pca and ppca fill only frames, boundaries and segments, from features.rotations.

[[nodiscard]] Segmentation segment_take(const TakeFeatures& features, const SegmenterParams& params);

/// The detection stage alone (paper_whole_take, recurrence, divergence): CCFs, candidates,
/// score and regions, no refinement or verification. The paper's detector, whose stream
/// refines each change as it goes, gives the stream's whole segmentation (segment_take).
/// Throws std::invalid_argument for pca and ppca.
[[nodiscard]] Segmentation detect_changes(const TakeFeatures& features,
                                          const SegmenterParams& params);

}  // namespace mocapseg
