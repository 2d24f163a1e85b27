// Scoring a segmentation against human labels (both truth formats of shared/data/README.md).
#pragma once

#include <string>
#include <vector>

#include "mocapseg/types.hpp"

namespace mocapseg {

/// A human segmentation of one take, in 0-based inclusive frames.
struct Truth {
  std::vector<Interval> segments;     ///< cover [0, frames) in order
  std::vector<std::string> labels;    ///< one per segment (format A: the label id as text)
  std::vector<Interval> transitions;  ///< annotated transition window around each boundary
                                      ///< (format B only; empty for format A)
  int frames = 0;
};

/// Reads format A (one line of 0.1 s label ids, Fox et al. 2014) or format B (subject 86 header
/// `86 01`, then `<label> a b c` lines, Barbic et al. 2004), told apart by content. For format A,
/// `frames` (the take's frame count) clips the last label; pass 0 to use 12 * entries.
/// Throws std::runtime_error naming `path:line:` on malformed content.
[[nodiscard]] Truth read_truth(const std::string& path, int frames);

struct BoundaryScore {
  int tolerance = 0;  ///< frames
  int matched = 0;
  int detected = 0;
  int truth = 0;
  double precision = 0, recall = 0, f1 = 0;
};

/// One-to-one matching of detected to true boundaries within +-tolerance frames (an optimal
/// matching: the largest number of pairs). Empty sets score 1 (nothing to find, nothing found).
[[nodiscard]] BoundaryScore score_boundaries(const std::vector<int>& detected,
                                             const std::vector<int>& truth, int tolerance);

struct SegmentError {
  int truth_index = 0;
  int matched_index = -1;  ///< detected segment overlapping this truth segment most, -1 if none
  int missed = 0;          ///< N_mis: frames in the matched segment that are not in the truth one
  int redundant = 0;       ///< N_reddn: frames of the truth segment missing from the matched one
  double error_rate = 0;   ///< eq. (20): (N_mis + N_reddn) / N, as a fraction (not percent)
};

struct Evaluation {
  BoundaryScore at_60;            ///< +-0.5 s at 120 fps
  BoundaryScore at_120;           ///< +-1 s
  std::vector<SegmentError> segment_errors;
  double max_error_rate = 0;
  double mean_error_rate = 0;
  double frame_accuracy = 0;      ///< frames whose detected segment is matched to their truth one
  double coverage_strict = 0;     ///< Kruger et al. 2017: every frame counts
  double coverage_tolerant = 0;   ///< transition windows left out (equals strict without windows)
};

/// Scores `detected` (covering [0, truth.frames)) against `truth`.
[[nodiscard]] Evaluation evaluate(const std::vector<Interval>& detected, const Truth& truth);

}  // namespace mocapseg
