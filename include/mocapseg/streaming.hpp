// The streaming segmenter: frames (or, offline, their feature rows) arrive one at a time; push()
// returns the boundary events each frame causes. Online counterparts of the offline steps, each
// with a fixed delay. The paper's detector (Method::paper, whose offline form is this stream):
//   features (0) -> sliding-window PPCA projection (0) -> Gaussian smoothing (3 sigma frames)
//   -> normalisation to [0, 180] over the last normalise_window values (0) -> extrema (1 frame,
//   more with hysteresis) -> run test and cut merge (RunWalker, CutMerger: shared with offline)
//   -> pairing of the two feature sets into pending regions -> provisional event.
// The scale-free detectors (Method::recurrence, Method::divergence), the same classes as offline:
//   features (0) -> RecurrenceDetector (`after` frames) or DivergenceDetector (`window` - 1)
//   -> score curve -> ScorePeakPicker (provisional at once, confirmed `confirmation` frames
//   later; a higher score before it is final, min_segment - 1 frames later, supersedes it: a
//   retraction and a new provisional) -> one pending region per peak.
// Then, for both:
//   refinement (refine_one and the GMM code, shared with offline) once both confidence regions
//   around a pending region are stable -> refined or retracted event. A boundary refined before
//   the next change was found is refined again if that change's pending region cuts into the
//   frames its refinement modelled -> a second refined event (if it moves) or a retraction.
#pragma once

#include <future>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "mocapseg/acclaim.hpp"
#include "mocapseg/ccf.hpp"
#include "mocapseg/features.hpp"
#include "mocapseg/kinematics.hpp"
#include "mocapseg/online_filters.hpp"
#include "mocapseg/recurrence.hpp"
#include "mocapseg/ring_buffer.hpp"
#include "mocapseg/score_peaks.hpp"
#include "mocapseg/segmenter.hpp"
#include "mocapseg/sliding_moments.hpp"

namespace mocapseg {

struct StreamParams {
  SegmenterParams segmenter;  ///< the offline parameters the online steps share
  int history = 1 << 14;      ///< frames of features kept for refinement (136 s at 120 fps)
  /// S: no new boundary for this long before refining; 0 (the default): a minimum segment
  /// (coarse.min_segment, 1.5 s), so that a boundary that could still be merged away as too
  /// short is not refined yet.
  int stable_frames = 0;
  /// L: frames each confidence region needs before refining (unless a settled neighbour bounds
  /// it). Where refinement models more on the right (RefineParams::context, 2 s), the boundary
  /// is refined again once those frames have come, so that it ends on the frames offline's
  /// refinement models; refining at L instead of waiting for them gives the refined event
  /// sooner. 0 (the default): a minimum segment.
  int min_side = 0;
  /// Frames between deciding to refine a boundary and the refined (or retracted) event (0.1 s).
  /// The decision snapshots its inputs, so the outcome is the same whether the GMM fits run on
  /// a worker thread meanwhile (`async_refinement`, the live runtime's choice: the segmenter
  /// thread never stalls on them) or at the due frame: same input, same events, either way.
  int refine_delay = 12;
  bool async_refinement = false;
};

[[nodiscard]] nlohmann::json to_json(const StreamParams& params);

/// The shortest history (frames) a segmenter accepts: what refining one boundary models, the
/// widest pending region and `--gmm-context` either side, plus how long after its pending region
/// a boundary waits for its last refinement. That is L frames of right side (`min_side`), or
/// the right context and then the next change, which can start within it, found (its
/// detector's look-ahead and reach back), superseded at most once (the picker's final delay)
/// and confirmed; then the refinement delay. The paper's cut windows span two extrema of its
/// CCF and have no fixed width: they count as two minimum segments, and its cuts as settled S
/// frames after the smoothing's delay. A next change that takes longer to settle (a score that
/// keeps rising, superseding peak after peak) can still outwait it: refinements_clipped()
/// counts what that costs. 1,360 frames (11.3 s) with the defaults. Throws
/// std::invalid_argument as the segmenter does for settings without a streaming form.
[[nodiscard]] int minimum_history(const StreamParams& params);

/// at_frame_rate of the segmenter's parameters and of the streaming frame counts (S, L,
/// refinement delay). `history` is a memory budget, kept in frames.
[[nodiscard]] StreamParams at_frame_rate(StreamParams params, double fps);

/// A boundary's events: provisional, then refined (again when a revision moves it) or
/// retracted (also after refined), never anything after retracted; `end` closes the stream.
enum class EventType { provisional, refined, retracted, end };
[[nodiscard]] std::string to_string(EventType type);

struct BoundaryEvent {
  EventType type = EventType::provisional;
  int id = 0;          ///< stable per boundary; never reused
  int frame = 0;       ///< the boundary: first frame of the new segment
  int emitted_at = 0;  ///< the frame being pushed when the event came out
  Interval pending;    ///< the pending region the boundary lies in
  double captured_at = 0;  ///< capture timestamp of the frame that caused the event, seconds
};

/// One frame from any source: the skeleton's channel values, its number and capture time.
struct Frame {
  const double* channels = nullptr;  ///< Skeleton::channels values, AMC order
  int number = 0;
  double timestamp = 0;  ///< seconds on the source's clock
};

/// The detector's curves at one frame, for a live view: the paper's detector, both feature sets'
/// normalised CCFs ([0, 180], eq. (14)); a scale-free detector, its score (`second` unused).
struct CurvePoint {
  int frame = -1;  ///< -1: none yet (smoothing or look-ahead delays them behind the frames pushed)
  double first = 0, second = 0;
};

class StreamingSegmenter {
 public:
  /// Throws std::invalid_argument for a method without a streaming form (pca, ppca,
  /// paper_whole_take).
  StreamingSegmenter(const Skeleton& skeleton, const StreamParams& params);
  /// A segmenter fed feature rows (push_features) instead of frames: offline's for the paper's
  /// detector, which is this stream run to the take's end (segment_take).
  explicit StreamingSegmenter(const StreamParams& params);
  /// Neither copyable nor movable: its feature channels refer to its own parameters.
  StreamingSegmenter(const StreamingSegmenter&) = delete;
  StreamingSegmenter& operator=(const StreamingSegmenter&) = delete;

  /// Consumes one frame; returns the events it caused (valid until the next call). A channel
  /// value that is not finite (a device's NaN) takes that channel's last finite value (0 before
  /// any), so one bad frame cannot poison the windows it enters; such frames are counted.
  /// Throws std::logic_error on a segmenter made without a skeleton.
  const std::vector<BoundaryEvent>& push(const Frame& frame);
  /// Consumes one frame's features, as push() does once it has computed them. The rows must be
  /// finite (offline features are: the readers refuse non-finite values); nothing is repaired,
  /// and a segmenter fed this way has no pose (positions()) or channels (segmented_channels()).
  const std::vector<BoundaryEvent>& push_features(const FeatureRow& angles,
                                                  const FeatureRow& distances, double timestamp);
  /// Ends the stream: flushes the delayed steps and decides every boundary still pending.
  const std::vector<BoundaryEvent>& finish();

  /// The segmentation of the refined boundaries so far (after finish(): the whole take).
  [[nodiscard]] std::vector<Interval> segments() const;
  /// After finish(), the take as offline reports it: the refined boundaries and segments, the
  /// changes kept (their candidates and pending regions, with the confidence regions around
  /// them) and, for the paper's detector, both normalised CCFs. Throws std::logic_error before
  /// finish() or when the history no longer holds the take's first frame.
  [[nodiscard]] Segmentation segmentation() const;
  [[nodiscard]] int frames() const { return frames_; }
  /// Frames pushed with a non-finite channel value, segmented with that value held.
  [[nodiscard]] int repaired_frames() const { return repaired_frames_; }
  /// The last pushed frame's channel values as segmented: non-finite ones held (push()).
  [[nodiscard]] const std::vector<double>& segmented_channels() const { return held_channels_; }
  /// Refinements started so far (each snapshots its neighbourhood: the one per-frame allocation
  /// besides events).
  [[nodiscard]] int refinements_started() const { return refinements_started_; }
  /// Refinements whose outcome has taken effect (without `async_refinement`, the frame that
  /// does this also runs the refinement; a revision that does not move its boundary emits no
  /// event).
  [[nodiscard]] int refinements_decided() const { return refinements_decided_; }
  /// Refinements that modelled fewer frames on the left than their neighbourhood holds, because
  /// the history no longer held them: the boundary may then lie elsewhere than with a longer
  /// history. With minimum_history none do unless a change waits unusually long for the next
  /// one to settle (a score that keeps rising for seconds); a stream reports a count above 0.
  [[nodiscard]] int refinements_clipped() const { return refinements_clipped_; }
  /// Changes still tracked: provisional, being refined, or refined with their pending region in
  /// the history. A refined boundary whose pending region has left the history is final (nothing
  /// that can still come models its frames) and is kept as its frame alone, so in a session of
  /// any length this stays below history / min_segment plus the few changes not yet decided, and
  /// so does the work each frame does over them.
  [[nodiscard]] int changes_held() const { return static_cast<int>(changes_.size()); }
  /// The newest values of the detector's curves, for a live view.
  [[nodiscard]] CurvePoint latest_curves() const;
  /// What latest_curves() holds: {"names": [one or two], "max": the top of their scale,
  /// "threshold": the score's peak threshold, or null for the CCFs}.
  [[nodiscard]] nlohmann::json curve_description() const;
  /// The last pushed frame's pose (forward kinematics), for a live view.
  [[nodiscard]] const JointPositions& positions() const { return positions_; }

 private:
  /// One feature set's chain, PPCA to merged cuts.
  class FeatureChannel {
   public:
    explicit FeatureChannel(const StreamParams& params);
    /// Feeds frame t's features; returns a new or updated candidate, if any.
    std::optional<Candidate> push(const FeatureRow& row);
    std::optional<Candidate> finish();
    /// Smoothed values so far (the newest one's frame is this minus one) and the newest one,
    /// normalised.
    [[nodiscard]] int smoothed() const { return smoothed_; }
    [[nodiscard]] double latest() const { return latest_; }
    /// The normalised values of frames 0 to frames - 1 (after finish(), with the history
    /// holding them all).
    [[nodiscard]] Eigen::VectorXd normalised_curve(int frames) const;

   private:
    std::optional<Candidate> push_smoothed(double value);
    std::optional<Candidate> push_cut(std::optional<Candidate> cut);

    const StreamParams& params_;
    SlidingMoments<kFeatureDims> moments_;
    std::optional<PpcaModel> model_;
    int frames_ = 0;
    OnlineGaussianSmoother smoother_;
    SlidingRange range_;  // eq. (14)'s min and max over the normalisation window
    OnlineExtrema maxima_, minima_;
    RunWalker maxima_walker_, minima_walker_;
    CutMerger merger_;
    RingBuffer<double> normalised_;
    int smoothed_ = 0;
    double latest_ = 0;
  };

  struct Change {
    int id = 0;
    PendingRegion pending;
    std::optional<Candidate> angle, distance;
    int last_update = 0;  ///< frame at which a candidate last joined this change
    /// Its candidate cannot change any more: a score peak confirmed (a higher score may still
    /// supersede it, which retracts it).
    bool confirmed = false;
    bool refined = false;
    int frame = 0;        ///< refined boundary
    int right_modelled = -1;  ///< last frame of the right side its refinement modelled
    Interval pending_modelled;  ///< the pending region its refinement split
    /// Its verification failed on a right side other than the one offline will model (fewer
    /// frames, or frames a change yet to be found may bound): refined again on that side, or
    /// retracted once it is final (decide_unverified), as offline verifies it there.
    bool unverified = false;
    /// The left side starts at or after this frame: after the pending region of a change that
    /// refinement retracted before it, because offline's confidence regions lie between all
    /// candidates, whichever of them verification keeps.
    int left_floor = 0;
    /// The right side ends at or before this frame: before the pending region of a change that
    /// refinement retracted after it, for the same reason.
    int right_ceiling = std::numeric_limits<int>::max();
    /// A refinement under way: its outcome (the refined frame, or nothing to retract) takes
    /// effect at frame `due`, whether it ran on a worker thread or runs then.
    std::shared_future<std::optional<int>> job;
    int due = 0;
    /// Where the boundary is as far as the stream has said: refined, else provisional.
    [[nodiscard]] int position() const { return refined ? frame : pending.provisional; }
  };

  StreamingSegmenter(const Skeleton* skeleton, const StreamParams& params);
  /// What push() and push_features() share, on angles_row_ and distances_row_.
  const std::vector<BoundaryEvent>& push_rows(double timestamp);
  /// `channels`, or their copy with each non-finite value replaced by the channel's last finite
  /// one.
  [[nodiscard]] const double* finite_channels(const double* channels);
  /// The next id, and the left bound a retracted last change left for it.
  [[nodiscard]] Change new_change();
  void add_candidate(const Candidate& candidate, bool from_angle);
  /// The CCF channels' cuts of one frame, taken by the paper's detector only.
  void add_cuts(const std::optional<Candidate>& angle, const std::optional<Candidate>& distance);
  /// A score peak (recurrence, divergence): a new change, or the newest one moved or made final.
  void add_peak(const ScorePeakPicker::Update& update);
  void set_pending(Change& change);
  /// One value of the recurrence score curve (per frame, in order): kept for the boundary test
  /// and, with the recurrence detector, fed to the peak picker.
  void on_recurrence_score(double value);
  /// One value of the detector's score curve (per frame, in order), to the peak picker.
  void on_detector_score(double value);
  /// No candidate can join it any more (or it is being, or has been, refined).
  [[nodiscard]] bool settled(const Change& change) const;
  void refine_ready(bool at_end);
  void refine(Change& change, int right_end);
  /// The last frame of the right side that offline's refinement models for changes_[index],
  /// once known: `context` frames past its pending region, or up to the next change's pending
  /// region once that change is settled, or the take's last frame at its end.
  [[nodiscard]] std::optional<int> offline_right_end(std::size_t index, bool at_end) const;
  /// Refines changes_[index] again when the right side offline models, now known, is not the
  /// one its refinement modelled.
  void revise_if_side_changed(std::size_t index, bool at_end);
  /// An unverified change: refined again on the right side offline models, or retracted once
  /// that side is final and was the one modelled. Returns true when it retracted (and erased) it.
  bool decide_unverified(std::size_t index, bool at_end);
  /// Whether the last refinement of `change` modelled what offline's does: its pending region
  /// as it now is, and a right side ending at `right_end`.
  [[nodiscard]] static bool modelled_as_offline(const Change& change, int right_end);
  /// Separates the newest change's pending region from the one before it as offline does
  /// (separate_neighbours), both rebuilt from their candidates.
  void separate_newest();
  /// Whether a change yet to be found may still bound the right side of changes_[index], the
  /// last change (a score peak's pending region cannot start before the scores seen so far).
  [[nodiscard]] bool a_change_to_come_may_bound(std::size_t index) const;
  /// Emits the retraction of changes_[index], whose verification failed, and erases it; its
  /// pending region still bounds the next change's left side.
  void retract_unverified(std::size_t index);
  void apply_refinements(bool all);
  /// Marks `change` refined at `frame`; a refined event unless it was refined there already.
  void set_refined(Change& change, int frame);
  void reverify_all();
  /// After finish(), the offline minimum segment's signal (short_segment_signal) of `take`, the
  /// whole take's features (when the history holds it all).
  [[nodiscard]] Eigen::MatrixXd short_segment_signal_of(const TakeFeatures& take) const;
  /// After finish(), the recurrence score of frames `oldest` on, for the boundary test
  /// (VerifyParams::min_novelty); empty without the test.
  [[nodiscard]] Eigen::VectorXd novelty_since(int oldest) const;
  void retract_near_end();
  /// Moves the refined boundaries whose pending region has left the history to
  /// retired_boundaries_ (changes_held()).
  void retire_past_history();
  /// Erases changes_[index]. A refinement still running on a worker thread is kept until it
  /// ends: the last reference to std::async's result waits for it, which would stall push().
  void erase_change(std::size_t index);
  [[nodiscard]] int confidence_start_before(std::size_t index) const;
  [[nodiscard]] TakeFeatures history_rows(const Interval& rows) const;
  void emit(EventType type, const Change& change, int frame);

  StreamParams params_;
  // Frames to features; none when the segmenter is fed feature rows.
  std::optional<Kinematics> kinematics_;
  std::optional<FeatureExtractor> extractor_;
  JointPositions positions_;
  std::vector<double> last_finite_, held_channels_;  // per channel; sized once
  int repaired_frames_ = 0;
  FeatureRow angles_row_, distances_row_;
  RingBuffer<FeatureRow> angle_history_, distance_history_;
  FeatureChannel angle_channel_, distance_channel_;  // the paper's detector's only
  // The recurrence score per frame, for the unit-free boundary test (VerifyParams::min_novelty);
  // it lags the newest frame by the detector's look-ahead.
  RecurrenceDetector recurrence_;
  ScoreCurveBuilder novelty_curve_;
  RingBuffer<double> novelty_;
  DivergenceDetector divergence_;
  ScoreCurveBuilder divergence_curve_{1};
  ScorePeakPicker peaks_;
  CurvePoint latest_score_;  // the scale-free detector's newest score value
  std::vector<Change> changes_;  // in frame order; refined ones stay while the history holds them
  std::vector<int> retired_boundaries_;  // refined boundaries before changes_, for segments()
  std::vector<std::shared_future<std::optional<int>>> abandoned_jobs_;  // erase_change()
  std::vector<BoundaryEvent> events_;
  int frames_ = 0;
  bool finished_ = false;
  int next_id_ = 0;
  int open_peak_id_ = -1;  // the change of the score peak the picker last reported fresh
  int next_left_floor_ = 0;  // a retracted last change's bound, for the change that comes next
  int refinements_started_ = 0;
  int refinements_decided_ = 0;
  int refinements_clipped_ = 0;
  double timestamp_ = 0;
};

}  // namespace mocapseg
