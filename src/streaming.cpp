#include "mocapseg/streaming.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <future>
#include <stdexcept>

#include "mocapseg/refine.hpp"
#include "mocapseg/verify.hpp"

namespace mocapseg {

nlohmann::json to_json(const StreamParams& p) {
  nlohmann::json json = to_json(p.segmenter);
  json["history"] = p.history;
  json["stable_frames"] = p.stable_frames;
  json["min_side"] = p.min_side;
  json["refine_delay"] = p.refine_delay;
  return json;
}

StreamParams at_frame_rate(StreamParams p, double fps) {
  p.segmenter = at_frame_rate(p.segmenter, fps);
  for (int* frames : {&p.stable_frames, &p.min_side, &p.refine_delay}) {
    require_duration(*frames);
    *frames = frames_at_rate(*frames, fps);
  }
  return p;
}

std::string to_string(EventType type) {
  switch (type) {
    case EventType::provisional: return "provisional";
    case EventType::refined: return "refined";
    case EventType::retracted: return "retracted";
    case EventType::end: return "end";
  }
  return "?";
}

// ---------------------------------------------------------------------------------------------
// One feature set: sliding PPCA -> eq. (11) -> smoothing -> normalisation -> extrema -> cuts.

StreamingSegmenter::FeatureChannel::FeatureChannel(const StreamParams& params)
    : params_(params),
      moments_(static_cast<std::size_t>(params.segmenter.ccf.ppca_window)),
      smoother_(params.segmenter.ccf.sigma),
      range_(static_cast<std::size_t>(params.segmenter.ccf.normalise_window)),
      maxima_(OnlineExtrema::maxima(params.segmenter.coarse.hysteresis)),
      minima_(OnlineExtrema::minima(params.segmenter.coarse.hysteresis)),
      maxima_walker_(params.segmenter.coarse),
      minima_walker_(params.segmenter.coarse),
      normalised_(static_cast<std::size_t>(params.history)) {}

std::optional<Candidate> StreamingSegmenter::FeatureChannel::push(const FeatureRow& row) {
  moments_.push(row.transpose());
  ++frames_;
  // Re-solve on a cadence; the first model as soon as the window can hold a covariance of rank 12.
  const bool due = model_ ? frames_ % params_.segmenter.ccf.resolve_every == 0
                          : moments_.count() >= 2 * static_cast<std::size_t>(kFeatureDims);
  if (due) {
    const PpcaModel* previous = model_ ? &*model_ : nullptr;
    model_ = fit_ppca(moments_.mean(), moments_.covariance(), params_.segmenter.ccf.ppca, previous);
  }
  const double z = model_ ? model_->project(row) : 0.0;
  const std::optional<double> smoothed = smoother_.push(z);
  return smoothed ? push_smoothed(*smoothed) : std::nullopt;
}

std::optional<Candidate> StreamingSegmenter::FeatureChannel::push_smoothed(double value) {
  // Eq. (14) over the normalisation window: its smoothed values set the [0, 180] range.
  range_.push(value);
  const double low = range_.low(), high = range_.high();
  const double normalised = high > low ? 180.0 * (value - low) / (high - low) : 0.0;
  latest_ = normalised;
  normalised_.push_back(normalised);
  ++smoothed_;
  std::optional<Candidate> result;
  if (const auto e = maxima_.push(normalised)) result = push_cut(maxima_walker_.push(e->extremum));
  if (const auto e = minima_.push(normalised)) {
    if (auto cut = push_cut(minima_walker_.push(e->extremum))) result = cut;
  }
  return result;
}

std::optional<Candidate> StreamingSegmenter::FeatureChannel::push_cut(std::optional<Candidate> cut) {
  if (!cut) return std::nullopt;
  merger_.push(*cut);
  merger_.keep_only_last();
  return merger_.candidates().back();
}

Eigen::VectorXd StreamingSegmenter::FeatureChannel::normalised_curve(int frames) const {
  Eigen::VectorXd curve(frames);
  for (int t = 0; t < frames; ++t) curve[t] = normalised_.at_absolute(static_cast<std::size_t>(t));
  return curve;
}

std::optional<Candidate> StreamingSegmenter::FeatureChannel::finish() {
  std::optional<Candidate> last;
  smoother_.finish([&](double value) {
    if (auto c = push_smoothed(value)) last = c;
  });
  maxima_.finish();
  minima_.finish();
  return last;
}

// ---------------------------------------------------------------------------------------------

namespace {

/// Throws std::invalid_argument for settings a stream cannot run.
void check_streamable(const StreamParams& params) {
  const Method method = params.segmenter.method;
  if (method == Method::pca || method == Method::ppca)
    throw std::invalid_argument("streaming: method '" + to_string(method) +
                                "' has no streaming form (paper, recurrence or divergence)");
  if (method == Method::paper_whole_take)
    throw std::invalid_argument("streaming: method 'paper-whole-take' fits its PPCA and [0, 180] "
                                "range to the whole take, so it has no streaming form; 'paper' "
                                "is its stream");
  // The stream holds a bounded history: refinement must model a bounded neighbourhood.
  if (params.segmenter.refine.context <= 0)
    throw std::invalid_argument("streaming: refinement needs a bounded context (--gmm-context "
                                "above 0), got " + std::to_string(params.segmenter.refine.context));
  // The stream keeps a change one feature set alone sees, as twists need (README): dropping
  // those is a setting of the whole-take steps' region pairing only.
  if (method == Method::paper && !params.segmenter.regions.keep_unpaired)
    throw std::invalid_argument("streaming: the paper's stream keeps a change one feature set "
                                "alone sees; --keep-unpaired false is a setting of "
                                "--method paper-whole-take");
  if (method == Method::paper && params.segmenter.ccf.resolve_every < 1)
    throw std::invalid_argument("streaming: the paper's detector re-solves its PPCA every "
                                "resolve_every frames (--resolve-every), which must be at least "
                                "1, got " + std::to_string(params.segmenter.ccf.resolve_every));
}

/// S and L resolved (0: a minimum segment).
StreamParams with_resolved_sides(StreamParams params) {
  for (int* frames : {&params.stable_frames, &params.min_side})
    if (*frames == 0) *frames = params.segmenter.coarse.min_segment;
  return params;
}

/// Where a detector's changes lie and when they are settled, in frames.
struct ChangeReach {
  int widest_pending = 0;  ///< the widest pending region
  int settled_after = 0;   ///< from a pending region's first frame to its change being settled
  int settles_within = 0;  ///< from a change being found to its being settled
};

ChangeReach change_reach(const StreamParams& resolved) {
  const SegmenterParams& s = resolved.segmenter;
  if (s.method == Method::paper) {
    const int window = 2 * s.coarse.min_segment;  // assumed: the windows have no fixed width
    const int found = window + OnlineGaussianSmoother(s.ccf.sigma).delay();
    return {window, found + resolved.stable_frames, resolved.stable_frames};
  }
  // A peak is found `look_ahead` frames after its frame and confirmed `confirmation()` frames
  // after it; a higher value up to delay() frames later supersedes it with a new peak, which
  // is confirmed as long after its own frame.
  const ScorePeakPicker picker = score_peak_picker(s);
  const int look_ahead =
      s.method == Method::recurrence ? s.recurrence.after : s.divergence.window - 1;
  const int settles_within = picker.delay() + picker.confirmation();
  return {picker.reach_before() + picker.reach_after() + 1,
          picker.reach_before() + look_ahead + settles_within, settles_within};
}

/// minimum_history of parameters whose sides are resolved.
int required_history(const StreamParams& resolved) {
  const ChangeReach reach = change_reach(resolved);
  const int context = resolved.segmenter.refine.context;
  // The last refinement comes once the right context has come and the next change, which can
  // start within it, has settled; or, with L beyond that, at L frames of right side, and
  // (should that refinement fail verification) once a next change found by then has settled.
  const int waited =
      std::max(context + reach.settled_after, resolved.min_side + reach.settles_within);
  return reach.widest_pending + context + waited + resolved.refine_delay;
}

/// The parameters checked for a stream, with S and L resolved.
StreamParams streamable(const StreamParams& params) {
  check_streamable(params);
  StreamParams resolved = with_resolved_sides(params);
  const int required = required_history(resolved);
  if (resolved.history < required)
    throw std::invalid_argument(
        "streaming: a history of " + std::to_string(resolved.history) +
        " frames (--history) cannot hold what refining a boundary models at these settings: it "
        "needs at least " + std::to_string(required) + " frames");
  return resolved;
}

bool uses_score_peaks(const StreamParams& params) {
  return params.segmenter.method == Method::recurrence ||
         params.segmenter.method == Method::divergence;
}

/// The recurrence score serves the recurrence detector and the boundary test (min_novelty).
bool needs_recurrence_score(const StreamParams& params) {
  return params.segmenter.method == Method::recurrence || params.segmenter.verify.min_novelty > 0;
}

}  // namespace

int minimum_history(const StreamParams& params) {
  check_streamable(params);
  return required_history(with_resolved_sides(params));
}

StreamingSegmenter::StreamingSegmenter(const Skeleton& skeleton, const StreamParams& params)
    : StreamingSegmenter(&skeleton, params) {}

StreamingSegmenter::StreamingSegmenter(const StreamParams& params)
    : StreamingSegmenter(nullptr, params) {}

StreamingSegmenter::StreamingSegmenter(const Skeleton* skeleton, const StreamParams& params)
    : params_(streamable(params)),
      last_finite_(skeleton ? static_cast<std::size_t>(skeleton->channels) : 0, 0.0),
      held_channels_(last_finite_.size(), 0.0),
      angle_history_(static_cast<std::size_t>(params.history)),
      distance_history_(static_cast<std::size_t>(params.history)),
      angle_channel_(params_),
      distance_channel_(params_),
      recurrence_(params.segmenter.recurrence),
      novelty_curve_(params.segmenter.recurrence.step),
      novelty_(static_cast<std::size_t>(params.history)),
      divergence_(params.segmenter.divergence),
      peaks_(score_peak_picker(params.segmenter)) {
  if (skeleton != nullptr) {
    kinematics_.emplace(*skeleton);
    extractor_.emplace(*skeleton);
    positions_.resize(3, kinematics_->joints());
  }
  events_.reserve(16);
  // Changes are at least a minimum segment apart: the history holds this many refined ones,
  // plus the few not yet decided (changes_held()).
  const int spacing = std::max(1, params_.segmenter.coarse.min_segment);
  changes_.reserve(static_cast<std::size_t>(params_.history / spacing + 16));
  retired_boundaries_.reserve(1024);  // then doubles as changes come (new_change): 4 bytes each
  abandoned_jobs_.reserve(4);
}

const std::vector<BoundaryEvent>& StreamingSegmenter::push(const Frame& frame) {
  if (!kinematics_)
    throw std::logic_error("StreamingSegmenter::push: made without a skeleton (push_features)");
  kinematics_->pose(finite_channels(frame.channels), positions_);
  extractor_->compute(positions_, angles_row_, distances_row_);
  return push_rows(frame.timestamp);
}

const std::vector<BoundaryEvent>& StreamingSegmenter::push_features(const FeatureRow& angles,
                                                                    const FeatureRow& distances,
                                                                    double timestamp) {
  angles_row_ = angles;
  distances_row_ = distances;
  return push_rows(timestamp);
}

const std::vector<BoundaryEvent>& StreamingSegmenter::push_rows(double timestamp) {
  events_.clear();
  timestamp_ = timestamp;
  angle_history_.push_back(angles_row_);
  distance_history_.push_back(distances_row_);
  ++frames_;
  if (needs_recurrence_score(params_)) {
    if (const auto score = recurrence_.push(angles_row_, distances_row_))
      novelty_curve_.add(*score, [this](double value) { on_recurrence_score(value); });
  }
  if (params_.segmenter.method == Method::divergence) {
    if (const auto score = divergence_.push(angles_row_, distances_row_))
      divergence_curve_.add(*score, [this](double value) { on_detector_score(value); });
  }
  // Only the paper's detector runs the CCF channels (its cuts; its levels for the minimum
  // segment): the scale-free ones compare mean poses there instead (short_segment_signal).
  if (!uses_score_peaks(params_))
    add_cuts(angle_channel_.push(angles_row_), distance_channel_.push(distances_row_));
  refine_ready(false);
  retire_past_history();
  return events_;
}

const std::vector<BoundaryEvent>& StreamingSegmenter::finish() {
  events_.clear();
  if (!uses_score_peaks(params_)) add_cuts(angle_channel_.finish(), distance_channel_.finish());
  if (needs_recurrence_score(params_)) {
    const auto append = [this](double value) { on_recurrence_score(value); };
    for (const auto& score : recurrence_.finish()) novelty_curve_.add(score, append);
    novelty_curve_.finish(frames_, append);
  }
  if (params_.segmenter.method == Method::divergence) {
    const auto append = [this](double value) { on_detector_score(value); };
    for (const auto& score : divergence_.finish()) divergence_curve_.add(score, append);
    divergence_curve_.finish(frames_, append);
  }
  if (uses_score_peaks(params_)) {
    if (const auto update = peaks_.finish()) add_peak(*update);
  }
  // Offline's order: every boundary is refined (each bounded by its neighbours' pending
  // regions) before a too-short last segment merges away.
  refine_ready(true);
  retract_near_end();
  reverify_all();
  finished_ = true;
  BoundaryEvent end;
  end.type = EventType::end;
  end.emitted_at = frames_ - 1;
  end.captured_at = timestamp_;
  events_.push_back(end);
  return events_;
}

void StreamingSegmenter::add_cuts(const std::optional<Candidate>& angle,
                                  const std::optional<Candidate>& distance) {
  if (angle) add_candidate(*angle, true);
  if (distance) add_candidate(*distance, false);
}

const double* StreamingSegmenter::finite_channels(const double* channels) {
  bool repaired = false;
  for (std::size_t c = 0; c < last_finite_.size(); ++c) {
    if (std::isfinite(channels[c])) {
      last_finite_[c] = channels[c];
    } else {
      repaired = true;
    }
    held_channels_[c] = last_finite_[c];
  }
  if (!repaired) return channels;
  ++repaired_frames_;
  return held_channels_.data();
}

void StreamingSegmenter::add_candidate(const Candidate& candidate, bool from_angle) {
  const int min_segment = params_.segmenter.coarse.min_segment;
  const int pair_gap = params_.segmenter.regions.pair_gap;
  const auto slot = [&](Change& c) -> std::optional<Candidate>& {
    return from_angle ? c.angle : c.distance;
  };
  // The channel may have merged this cut into its previous candidate: that candidate's change
  // then moves (CutMerger keeps one candidate per change of behaviour).
  Change* target = nullptr;
  const auto decided = [](const Change& c) { return c.refined || c.job.valid(); };
  for (Change& c : changes_) {
    if (decided(c)) continue;
    const auto& own = slot(c);
    if (own && own->window.start <= candidate.window.end && candidate.window.start <= own->window.end) {
      target = &c;
      break;
    }
  }
  if (target == nullptr) {
    for (Change& c : changes_)
      if (!decided(c) && !slot(c) && std::abs(c.pending.provisional - candidate.frame) <= pair_gap)
        target = &c;
  }
  bool created = false;
  if (target == nullptr) {
    // Online counterpart of the minimum segment: a cut this close to a known change, or to the
    // take's start, would leave a segment too short to keep (offline merges it away).
    if (candidate.frame < min_segment) return;
    if (!retired_boundaries_.empty() && candidate.frame - retired_boundaries_.back() < min_segment)
      return;
    for (const Change& c : changes_) {
      const int at = c.position();
      if (std::abs(at - candidate.frame) < min_segment) return;
    }
    changes_.push_back(new_change());
    target = &changes_.back();
    created = true;
  }
  slot(*target) = candidate;
  target->last_update = frames_ - 1;
  set_pending(*target);
  std::sort(changes_.begin(), changes_.end(), [](const Change& a, const Change& b) {
    return a.position() < b.position();
  });
  if (created) {
    for (const Change& c : changes_)
      if (c.id == next_id_ - 1) emit(EventType::provisional, c, c.pending.provisional);
  }
}

void StreamingSegmenter::set_pending(Change& change) {
  if (change.angle && change.distance) {
    change.pending = paired_region(*change.angle, *change.distance);
  } else {
    const Candidate& only = change.angle ? *change.angle : *change.distance;
    change.pending = {only.window, only.frame, change.angle.has_value(), change.distance.has_value()};
  }
  change.pending.frames.end = std::min(change.pending.frames.end, frames_ - 1);
}

void StreamingSegmenter::separate_newest() {
  // Offline separates the final candidates' pending regions; the newest candidate may still
  // move, so the one before it is rebuilt from its own candidate and separated again.
  const std::size_t count = changes_.size();
  if (count < 2) return;
  Change& before = changes_[count - 2];
  set_pending(before);
  if (count >= 3) separate_neighbours(changes_[count - 3].pending, before.pending);
  separate_neighbours(before.pending, changes_[count - 1].pending);
}

void StreamingSegmenter::on_recurrence_score(double value) {
  novelty_.push_back(value);
  if (params_.segmenter.method == Method::recurrence) on_detector_score(value);
}

void StreamingSegmenter::on_detector_score(double value) {
  latest_score_ = {peaks_.frames(), value, 0.0};
  if (const auto update = peaks_.push(value)) add_peak(*update);
}

void StreamingSegmenter::add_peak(const ScorePeakPicker::Update& update) {
  const auto open = std::find_if(changes_.begin(), changes_.end(),
                                 [&](const Change& c) { return c.id == open_peak_id_; });
  if (update.supersedes && open != changes_.end()) {
    // A higher score came after the open peak was confirmed (and perhaps refined): that
    // boundary is void, as offline never had it. (Refinement may have retracted it already.)
    emit(EventType::retracted, *open, open->position());
    erase_change(static_cast<std::size_t>(open - changes_.begin()));
  }
  if (update.fresh) {
    // Peaks come in frame order, at least min_segment apart: a new one is the last change.
    changes_.push_back(new_change());
    open_peak_id_ = changes_.back().id;
  } else if (open == changes_.end() || open->refined || open->unverified || open->job.valid()) {
    return;  // retracted, or decided (or deciding) once confirmed: nothing moves it
  }
  Change& change = update.fresh ? changes_.back() : *open;
  // One score over both feature sets: the peak stands for both (its pending region is its
  // window, as offline's build_fused_regions makes it).
  change.angle = change.distance = update.candidate;
  change.confirmed = update.confirmed;
  change.last_update = frames_ - 1;
  set_pending(change);
  separate_newest();
  if (update.fresh) emit(EventType::provisional, change, change.pending.provisional);
}

StreamingSegmenter::Change StreamingSegmenter::new_change() {
  // A new change comes with an event, where allocating is allowed: the retired boundaries grow
  // here, so that retiring (on any frame) never does.
  if (retired_boundaries_.capacity() < retired_boundaries_.size() + changes_.size() + 1)
    retired_boundaries_.reserve(2 * retired_boundaries_.capacity());
  Change change;
  change.id = next_id_++;
  change.left_floor = next_left_floor_;
  return change;
}

int StreamingSegmenter::confidence_start_before(std::size_t index) const {
  // As offline: the confidence region starts after the pending region before it, wherever
  // refinement put that boundary, or after one whose boundary refinement retracted.
  const int floor = std::min(changes_[index].left_floor, changes_[index].pending.frames.start);
  return index == 0 ? floor : std::max(floor, changes_[index - 1].pending.frames.end + 1);
}

bool StreamingSegmenter::settled(const Change& change) const {
  if (change.refined || change.job.valid()) return true;
  // A score peak is settled once confirmed; the paper's cuts once none joined for S frames.
  return uses_score_peaks(params_) ? change.confirmed
                                   : frames_ - 1 - change.last_update >= params_.stable_frames;
}

void StreamingSegmenter::refine_ready(bool at_end) {
  const int now = frames_ - 1;
  // At the end, refinements under way land first, so that each can still be revised against
  // the changes the end has made final.
  if (at_end) apply_refinements(true);
  for (std::size_t k = 0; k < changes_.size(); ++k) {
    Change& change = changes_[k];
    if (change.job.valid()) continue;
    const bool last = k + 1 == changes_.size();
    // A refined boundary whose revision failed verification is unverified again.
    if (change.unverified) {
      if (decide_unverified(k, at_end)) --k;
      continue;
    }
    if (change.refined) {
      revise_if_side_changed(k, at_end);
      continue;
    }
    const int left_length = change.pending.frames.start - confidence_start_before(k);
    const int right_end =
        std::min(last ? now : changes_[k + 1].pending.frames.start - 1, change.right_ceiling);
    const int right_length = right_end - change.pending.frames.end;
    // A side bounded by a settled neighbour (or the take's first frame, or a retracted change's
    // pending region) cannot grow: waiting for L frames there would wait for ever (two changes
    // closer than 2 L + their pending regions).
    const bool left_ready = left_length >= params_.min_side || k == 0 || settled(changes_[k - 1]);
    // With L frames on the right, refinement models fewer than offline's `context`: it is
    // revised once they have come (revise_if_side_changed).
    const bool right_ready = right_length >= params_.min_side ||
                             (!last && settled(changes_[k + 1])) ||
                             right_end == change.right_ceiling;
    const bool stable = settled(change) && left_ready && right_ready;
    if (!stable && !at_end) continue;
    refine(change, right_end);
  }
  apply_refinements(at_end);
}

std::optional<int> StreamingSegmenter::offline_right_end(std::size_t index, bool at_end) const {
  const Change& change = changes_[index];
  const int full =
      std::min(change.pending.frames.end + params_.segmenter.refine.context, change.right_ceiling);
  if (index + 1 < changes_.size()) {
    if (!settled(changes_[index + 1])) return std::nullopt;
    return std::min(full, changes_[index + 1].pending.frames.start - 1);
  }
  const int now = frames_ - 1;
  if (now >= full) return full;
  if (at_end) return now;
  return std::nullopt;
}

void StreamingSegmenter::revise_if_side_changed(std::size_t index, bool at_end) {
  // Refined on fewer frames than offline models (the right side had only L), before the next
  // change was found (on frames of its pending region, which bounds offline's), or before its
  // pending region was separated from the next one's: refine it again on offline's frames.
  const std::optional<int> end = offline_right_end(index, at_end);
  if (end && !modelled_as_offline(changes_[index], *end)) refine(changes_[index], *end);
}

bool StreamingSegmenter::decide_unverified(std::size_t index, bool at_end) {
  Change& change = changes_[index];
  const std::optional<int> end = offline_right_end(index, at_end);
  if (end && !modelled_as_offline(change, *end)) {  // offline models other frames: try those
    change.unverified = false;
    refine(change, *end);
    return false;
  }
  if (!at_end && (!end || a_change_to_come_may_bound(index))) return false;
  retract_unverified(index);
  return true;
}

bool StreamingSegmenter::modelled_as_offline(const Change& change, int right_end) {
  return change.right_modelled == right_end && change.pending_modelled == change.pending.frames;
}

bool StreamingSegmenter::a_change_to_come_may_bound(std::size_t index) const {
  if (index + 1 < changes_.size()) return false;  // the next change, settled, bounds it
  // The paper's cuts come from extrema that smoothing and hysteresis report late, and pairing
  // can move a region back: no bound on where the next one starts.
  if (!uses_score_peaks(params_)) return false;
  // A peak is found at the frame being pushed: none to come has its window start earlier.
  return peaks_.frames() - peaks_.reach_before() <= changes_[index].right_modelled;
}

void StreamingSegmenter::retract_unverified(std::size_t index) {
  const Change& change = changes_[index];
  emit(EventType::retracted, change, change.position());
  if (index > 0)
    changes_[index - 1].right_ceiling =
        std::min(changes_[index - 1].right_ceiling, change.pending.frames.start - 1);
  const int floor = change.pending.frames.end + 1;
  if (index + 1 < changes_.size())
    changes_[index + 1].left_floor = std::max(changes_[index + 1].left_floor, floor);
  else
    next_left_floor_ = floor;
  erase_change(index);
}

void StreamingSegmenter::apply_refinements(bool all) {
  const int now = frames_ - 1;
  for (std::size_t k = 0; k < changes_.size(); ++k) {
    Change& change = changes_[k];
    if (!change.job.valid() || (!all && change.due > now)) continue;
    const std::optional<int> outcome = change.job.get();
    change.job = {};
    ++refinements_decided_;
    if (!outcome) {
      // Failed: final only on the frames offline's refinement models, which may not all be
      // known yet (decide_unverified; refine_ready decides it later otherwise).
      change.unverified = true;
      if (decide_unverified(k, all)) --k;
      else if (all && change.job.valid()) --k;  // refined again on offline's frames: apply it too
      continue;
    }
    set_refined(change, *outcome);
  }
}

void StreamingSegmenter::set_refined(Change& change, int frame) {
  const bool moves = !change.refined || change.frame != frame;  // a revision may not move it
  change.refined = true;
  change.frame = frame;
  if (moves) emit(EventType::refined, change, frame);
}

void StreamingSegmenter::retract_near_end() {
  // A last segment shorter than min_segment merges into the one before it, as offline.
  const int last_start = frames_ - params_.segmenter.coarse.min_segment;
  for (std::size_t k = changes_.size(); k-- > 0;) {
    const Change& c = changes_[k];
    if (c.position() <= last_start) break;
    emit(EventType::retracted, c, c.position());
    erase_change(k);
  }
}

void StreamingSegmenter::retire_past_history() {
  const int oldest = static_cast<int>(angle_history_.first_absolute());
  std::size_t retired = 0;
  // In frame order: the first ones leave the history first. An unverified or refining change
  // is not final yet, nor is any after it. The two newest stay whatever their age: a new
  // candidate re-separates the pending region of the one before it from the one before that
  // (separate_newest), which must still be a change for that.
  while (retired + 2 < changes_.size()) {
    const Change& c = changes_[retired];
    if (!c.refined || c.unverified || c.job.valid() || c.pending.frames.end >= oldest) break;
    retired_boundaries_.push_back(c.frame);
    ++retired;
  }
  if (retired > 0)
    changes_.erase(changes_.begin(), changes_.begin() + static_cast<std::ptrdiff_t>(retired));
  std::erase_if(abandoned_jobs_, [](const std::shared_future<std::optional<int>>& job) {
    return job.wait_for(std::chrono::seconds(0)) != std::future_status::timeout;
  });
}

void StreamingSegmenter::erase_change(std::size_t index) {
  if (changes_[index].job.valid()) abandoned_jobs_.push_back(std::move(changes_[index].job));
  changes_.erase(changes_.begin() + static_cast<std::ptrdiff_t>(index));
}

void StreamingSegmenter::reverify_all() {
  // With the take complete, every segment is whole: the offline verification over the frames
  // still held decides which refined boundaries survive (the others are retracted).
  const int oldest = static_cast<int>(angle_history_.first_absolute());
  std::vector<int> held;
  for (const Change& c : changes_)
    if (c.refined && c.frame > oldest) held.push_back(c.frame - oldest);
  if (held.empty()) return;
  // The minimum segment needs the whole take (a segment's length before the frames held is
  // unknown).
  const TakeFeatures rows = history_rows({oldest, frames_ - 1});
  const std::vector<int> kept = check_whole_segments(
      std::move(held), rows, oldest == 0 ? short_segment_signal_of(rows) : Eigen::MatrixXd(),
      novelty_since(oldest), params_.segmenter);
  for (std::size_t k = 0; k < changes_.size(); ++k) {
    Change& c = changes_[k];
    if (!c.refined || c.frame <= oldest) continue;
    if (std::find(kept.begin(), kept.end(), c.frame - oldest) != kept.end()) continue;
    emit(EventType::retracted, c, c.frame);
    erase_change(k);
    --k;
  }
}

Eigen::MatrixXd StreamingSegmenter::short_segment_signal_of(const TakeFeatures& take) const {
  // The paper's detector: after finish() both channels hold a normalised value for every frame
  // held. The scale-free detectors do not run them and need no level.
  Eigen::VectorXd level;
  if (!uses_score_peaks(params_))
    level = 0.5 * (angle_channel_.normalised_curve(frames_) +
                   distance_channel_.normalised_curve(frames_));
  return short_segment_signal(params_.segmenter.method, take, level);
}

Eigen::VectorXd StreamingSegmenter::novelty_since(int oldest) const {
  // Without the test the curve is not needed, and may not have been kept (needs_recurrence_score).
  if (params_.segmenter.verify.min_novelty <= 0) return {};
  // After finish() it holds a value for each frame, in a ring as long as the features' history:
  // the frames held.
  Eigen::VectorXd curve(frames_ - oldest);
  for (int t = oldest; t < frames_; ++t)
    curve[t - oldest] = novelty_.at_absolute(static_cast<std::size_t>(t));
  return curve;
}

TakeFeatures StreamingSegmenter::history_rows(const Interval& rows) const {
  TakeFeatures features;
  features.angles.resize(rows.length(), kFeatureDims);
  features.distances.resize(rows.length(), kFeatureDims);
  for (int t = rows.start; t <= rows.end; ++t) {
    features.angles.row(t - rows.start) = angle_history_.at_absolute(static_cast<std::size_t>(t));
    features.distances.row(t - rows.start) =
        distance_history_.at_absolute(static_cast<std::size_t>(t));
  }
  return features;
}

void StreamingSegmenter::refine(Change& change, int right_end) {
  const auto index = static_cast<std::size_t>(&change - changes_.data());
  const int oldest = static_cast<int>(angle_history_.first_absolute());
  const Interval pending = change.pending.frames;
  // Bounded neighbourhood: the GMM fits cost what `context` frames cost, however long a segment.
  const int context = params_.segmenter.refine.context;
  const int left_start = std::max(confidence_start_before(index), pending.start - context);
  if (left_start < oldest) ++refinements_clipped_;
  const Interval span{std::max(left_start, oldest), std::min(right_end, pending.end + context)};
  change.right_modelled = span.end;
  change.pending_modelled = pending;
  if (pending.start - span.start < 2 || span.end - pending.end < 2 || pending.empty()) {
    set_refined(change, change.pending.provisional);  // too little on one side to model it
    return;
  }
  // The offline code on this neighbourhood: two confidence regions around one pending region,
  // on a snapshot of it, so the job shares nothing with this thread.
  TakeFeatures local = history_rows(span);
  Regions regions;
  regions.confidence = {{0, pending.start - span.start - 1},
                        {pending.end - span.start + 1, span.end - span.start}};
  PendingRegion local_pending = change.pending;
  local_pending.frames = {pending.start - span.start, pending.end - span.start};
  local_pending.provisional -= span.start;
  regions.pending = {local_pending};
  const RefineParams refine = params_.segmenter.refine;
  const VerifyParams verify = params_.segmenter.verify;
  const int offset = span.start;
  auto job = [local = std::move(local), regions = std::move(regions), refine, verify,
              offset]() -> std::optional<int> {
    const std::vector<int> verified = keep_distinct_neighbourhoods(
        local, regions, refine_boundaries(local, regions, refine), refine.context, verify,
        refine.gmm);
    if (verified.empty()) return std::nullopt;
    return verified.front() + offset;
  };
  change.job = std::async(params_.async_refinement ? std::launch::async : std::launch::deferred,
                          std::move(job))
                   .share();
  change.due = frames_ - 1 + params_.refine_delay;
  ++refinements_started_;
}

void StreamingSegmenter::emit(EventType type, const Change& change, int frame) {
  BoundaryEvent event;
  event.type = type;
  event.id = change.id;
  event.frame = frame;
  event.emitted_at = frames_ - 1;
  event.pending = change.pending.frames;
  event.captured_at = timestamp_;
  events_.push_back(event);
}

CurvePoint StreamingSegmenter::latest_curves() const {
  if (uses_score_peaks(params_)) return latest_score_;
  // Both channels smooth with the same sigma, so their values belong to the same frame.
  return {angle_channel_.smoothed() - 1, angle_channel_.latest(), distance_channel_.latest()};
}

nlohmann::json StreamingSegmenter::curve_description() const {
  if (!uses_score_peaks(params_))
    return {{"names", {"angle CCF", "distance CCF"}}, {"max", 180.0}, {"threshold", nullptr}};
  const double threshold = score_threshold(params_.segmenter);
  // Three times the threshold shows a peak's height against it; higher values are clipped.
  return {{"names", {score_label(params_.segmenter.method)}}, {"max", 3.0 * threshold},
          {"threshold", threshold}};
}

Segmentation StreamingSegmenter::segmentation() const {
  if (!finished_) throw std::logic_error("StreamingSegmenter::segmentation: before finish()");
  if (frames_ > 0 && angle_history_.first_absolute() > 0)
    throw std::logic_error("StreamingSegmenter::segmentation: the history (" +
                           std::to_string(params_.history) + " frames) no longer holds the take's "
                           "first frame");
  Segmentation result;
  result.frames = frames_;
  result.segments = segments();
  result.boundaries = boundaries_from_segments(result.segments);
  std::vector<PendingRegion> pending;
  for (const Change& c : changes_) {
    if (!c.refined) continue;
    pending.push_back(c.pending);
    if (c.angle) result.angle_candidates.push_back(*c.angle);
    if (c.distance) result.distance_candidates.push_back(*c.distance);
  }
  result.regions = regions_around(std::move(pending), frames_);
  if (!uses_score_peaks(params_)) {
    result.angle_ccf.normalised = angle_channel_.normalised_curve(frames_);
    result.distance_ccf.normalised = distance_channel_.normalised_curve(frames_);
  }
  return result;
}

std::vector<Interval> StreamingSegmenter::segments() const {
  std::vector<int> boundaries = retired_boundaries_;
  for (const Change& c : changes_)
    if (c.refined) boundaries.push_back(c.frame);
  return segments_from_boundaries(boundaries, frames_);
}

}  // namespace mocapseg
