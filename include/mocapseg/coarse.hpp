// Coarse segmentation of one normalised CCF (paper section 4.1): extrema, the sub-interval
// standard-deviation test on the maxima and on the minima, their combination, a minimum length.
#pragma once

#include <Eigen/Dense>
#include <optional>
#include <string>
#include <vector>

#include "mocapseg/types.hpp"

namespace mocapseg {

struct Extremum {
  int frame = 0;
  double value = 0;
};

/// Local maxima (or minima) of `signal`: a frame whose value exceeds its left neighbour and is
/// not exceeded by its right one (the first frame of a plateau). `hysteresis` > 0 keeps only
/// extrema the signal leaves by at least that much on both sides: on the left it must have
/// fallen that far since the last frame at or above the extremum (so of equal extrema with no
/// such fall between them only the first is kept), on the right before anything exceeds it.
/// 0 keeps every one. OnlineExtrema (online_filters.hpp) confirms exactly these, each as soon as
/// the right-hand fall happens.
[[nodiscard]] std::vector<Extremum> local_maxima(const Eigen::VectorXd& signal,
                                                 double hysteresis = 0);
[[nodiscard]] std::vector<Extremum> local_minima(const Eigen::VectorXd& signal,
                                                 double hysteresis = 0);

/// The printed test |zstd - zmean| > tval is degenerate on [0, 180] (METHOD.md 3.2). Readings:
enum class RunTest {
  std_dev,     ///< zstd > tval: the run's spread grew past tval (default, see docs/open-points.md)
  deviation,   ///< |z_new - zmean| > tval: the new extremum left the run's level
  literal,     ///< |zstd - zmean| > tval, as printed
};
[[nodiscard]] RunTest parse_run_test(const std::string& name);
[[nodiscard]] std::string to_string(RunTest test);

/// A boundary candidate: its best frame and the window it may lie in (between the two extrema
/// the test separated).
struct Candidate {
  int frame = 0;
  Interval window;
  friend bool operator==(const Candidate&, const Candidate&) = default;
};

struct CoarseParams {
  double tval = 15.0;               ///< paper section 5: 12 (Seq1), 15 (Seq2 = 13_30)
  RunTest test = RunTest::std_dev;
  /// Shortest segment, frames; the paper gives none (METHOD.md 3.5). 1.5 s: shorter than one
  /// or two motion cycles is not a behaviour a user cuts a clip for.
  int min_segment = 180;
  double hysteresis = 0;            ///< on [0, 180]; see local_maxima
};

/// Step 2 one extremum at a time (offline and streaming share it): the run is the extrema since
/// the last cut, the newest last; when the test on the run passes, a cut falls between the two
/// newest and the run restarts at the newest. O(1) per extremum: the run keeps sums, not values.
class RunWalker {
 public:
  explicit RunWalker(const CoarseParams& params) : test_(params.test), tval_(params.tval) {}
  /// The cut this extremum causes, if any.
  [[nodiscard]] std::optional<Candidate> push(const Extremum& extremum) noexcept;

 private:
  RunTest test_;
  double tval_;
  int count_ = 0;
  double sum_ = 0, sum_squares_ = 0;
  Extremum previous_;
};

/// Step 4's merge, one cut at a time: a cut whose window overlaps the last candidate's merges
/// into it (the window becomes the overlap); otherwise it starts a new candidate.
class CutMerger {
 public:
  /// Merges `cut` into the last candidate when their windows overlap, else appends it.
  void push(const Candidate& cut);
  /// Mutable, so that offline can move the list out.
  [[nodiscard]] std::vector<Candidate>& candidates() { return candidates_; }
  /// Streaming keeps only the newest candidate (the only one a cut can still merge into), so
  /// the list stays within its first allocation.
  void keep_only_last();

 private:
  std::vector<Candidate> candidates_;
};

/// Step 2 for one extremum sequence: walk the run, cut between elements index+i-1 and index+i
/// when the test on elements index..index+i passes. Each cut's window spans the two extrema.
[[nodiscard]] std::vector<Candidate> cut_extrema(const std::vector<Extremum>& extrema,
                                                 const CoarseParams& params);

/// Step 4 (METHOD.md open point), decision: a cut of the maxima and a cut of the minima whose
/// windows overlap describe one change; they merge into one candidate whose window is the
/// overlap. Cuts found by only one sequence are kept. Steps 5: a segment shorter than
/// min_segment merges into the neighbour whose mean level is closer.
[[nodiscard]] std::vector<Candidate> combine_cuts(std::vector<Candidate> maxima_cuts,
                                                  std::vector<Candidate> minima_cuts,
                                                  const Eigen::VectorXd& signal,
                                                  const CoarseParams& params);

/// Merges away segments shorter than min_frames: the shortest first, into the neighbour whose
/// mean of `signal` is closer. `signal` has a row per frame: one column (a CCF level) or several
/// (a pose; the distance between means is Euclidean). Used by every detector.
[[nodiscard]] std::vector<Candidate> enforce_min_segment(std::vector<Candidate> candidates,
                                                         const Eigen::MatrixXd& signal,
                                                         int min_frames);

/// The same for refined boundaries (first frames of segments, ascending), which have no windows.
[[nodiscard]] std::vector<int> enforce_min_segment(const std::vector<int>& boundaries,
                                                   const Eigen::MatrixXd& signal, int min_frames);

/// Steps 1-5 on one normalised CCF.
[[nodiscard]] std::vector<Candidate> coarse_segment(const Eigen::VectorXd& normalised,
                                                    const CoarseParams& params);

}  // namespace mocapseg
