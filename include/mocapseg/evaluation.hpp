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
/// `86 01`, then `<label> a b c` lines, Barbic et al. 2004), told apart by content: format B when
/// the first line holds exactly two integers and either the second has two digits or more (CMU's
/// trial numbers: `86 01`) or the next non-blank line starts with a word. So `86 1` alone is
/// format A (labels 86 and 1), and `86 01` alone is format B without segments, an error.
/// Format A's label ids are positive integers.
/// `frames` is the take's frame count; pass 0 to use the file's own (format A: 12 * entries,
/// format B: the last line's b). When given, both formats clip or extend the last segment to it:
/// segments starting at or after `frames` are dropped with their boundary and transition window,
/// windows are clipped to [0, frames), and the last kept segment ends at frames - 1.
/// Format B: 1-based `b` ends a segment, so the next one starts at 0-based frame b; the window
/// [a, c] becomes 0-based [a - 1, c - 1]; the last line must have a = b = c.
/// Throws std::runtime_error `path:line: expected ...` on malformed content (`path:0:` when the
/// file cannot be opened), std::invalid_argument on frames < 0.
[[nodiscard]] Truth read_truth(const std::string& path, int frames);

struct BoundaryScore {
  int tolerance = 0;  ///< frames
  int matched = 0;
  int detected = 0;
  int truth = 0;
  double precision = 0, recall = 0, f1 = 0;
  /// Mean |detected - true| over the matched pairs, frames (0 when none): how close the boundaries
  /// F1 counts as found are to the human cuts.
  double mean_offset = 0;
};

/// One-to-one matching of detected to true boundaries within +-tolerance frames (an optimal
/// matching: the largest number of pairs). Empty sets score 1 (nothing to find, nothing found):
/// no detections give precision 1, no truth gives recall 1, f1 = 0 when precision + recall = 0.
/// Inputs need not be sorted; duplicates are matched at most once each. Throws
/// std::invalid_argument on a negative tolerance.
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

/// Scores `detected` (covering [0, truth.frames)) against `truth`. Ties in "overlaps most" go to
/// the earlier segment. frame_accuracy is one-to-one: a detected segment that is the best match of
/// several truth segments counts only for the one it overlaps most. coverage_tolerant is 1 when
/// every frame lies in a transition window. Throws std::invalid_argument when truth.frames <= 0
/// or when `detected` or truth.segments are not non-empty intervals covering [0, frames) in order.
[[nodiscard]] Evaluation evaluate(const std::vector<Interval>& detected, const Truth& truth);

/// Frame `frame` of a take captured at `fps`, in the 120-fps frames both truth formats count: the
/// same time, rounded to the nearest frame. Throws as rescale_frame.
[[nodiscard]] int frame_at_120_fps(int frame, double fps);

/// `truth` (120-fps frames) on a take of `frames` frames captured at `fps`: each segment and
/// transition window at the same times, in the take's frames, the last segment ending at
/// frames - 1; a segment shorter than a frame there is dropped with its label.
[[nodiscard]] Truth truth_at_rate(const Truth& truth, int frames, double fps);

/// A segmentation of `frames` frames captured at `fps` in 120-fps frames (frame_at_120_fps of
/// each boundary and of `frames`); unchanged at 120 fps.
[[nodiscard]] std::vector<Interval> segments_at_120_fps(const std::vector<Interval>& segments,
                                                        int frames, double fps);

}  // namespace mocapseg
