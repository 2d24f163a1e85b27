#include "options.hpp"

#include <filesystem>
#include <iomanip>
#include <sstream>

namespace mocapseg::cli {

namespace {

/// A bound as the user would write it: 1048576, not 1.04858e+06.
std::string bound_text(double bound) {
  std::ostringstream text;
  text << std::setprecision(15) << bound;
  return text.str();
}

}  // namespace

CLI::Validator at_least(double low, bool strict, double high, const std::string& name) {
  const std::string floor = std::string(strict ? "above " : "at least ") + bound_text(low);
  const std::string range = floor + (std::isinf(high) ? "" : " and at most " + bound_text(high));
  return CLI::Validator(
      [=](std::string& value) -> std::string {
        double number = 0;
        if (!CLI::detail::lexical_cast(value, number) || std::isnan(number))
          return "must be a number " + range + ", got " + value;
        if (number > high) return "must be at most " + bound_text(high) + ", got " + value;
        if (std::isinf(number)) return "must be finite, got " + value;
        if (strict ? number > low : number >= low) return {};
        return "must be " + floor + ", got " + value;
      },
      !name.empty() ? name : strict ? "POSITIVE" : "NONNEGATIVE");
}

void add_take_files(CLI::App& command, TakeOptions& take) {
  auto* asf = command.add_option("--asf", take.asf, "ASF skeleton file")->check(CLI::ExistingFile);
  auto* amc = command.add_option("--amc", take.amc, "AMC motion file")->check(CLI::ExistingFile);
  command.add_option("--bvh", take.bvh, "BVH take, instead of --asf/--amc (CMU's joint names)")
      ->check(CLI::ExistingFile)->excludes(asf)->excludes(amc);
  command.add_option("--fps", take.fps,
                     "the take's capture rate (0 = the file's: a BVH's Frame Time, 120 for AMC); "
                     "frame-count parameters are 120-fps frames, scaled to it")
      ->check(at_least(0.0, false, kMaxFrameRate))->capture_default_str();
}

void add_take_options(CLI::App& command, TakeOptions& take) {
  add_take_files(command, take);
  command.add_option("--frames", take.frames, "use only the first N frames (0 = all)")
      ->check(kNonNegative);
}

namespace {

/// Barbic et al.'s PCA and PPCA parameters (barbic.hpp), --pca-* and --ppca-*.
void add_barbic_options(CLI::App& c, BarbicPcaParams& pca, BarbicPpcaParams& ppca) {
  c.add_option("--pca-k", pca.initial_frames, "pca: frames that fix the dimension r")
      ->check(CLI::Range(2, kMaxDurationFrames))->capture_default_str();
  c.add_option("--pca-tau", pca.tau, "pca: variance fraction the r directions keep")
      ->check(kFraction)->capture_default_str();
  c.add_option("--pca-lag", pca.lag, "pca: l of the error derivative e_i - e_{i-l}, frames")
      ->check(CLI::Range(1, kMaxDurationFrames))->capture_default_str();
  c.add_option("--pca-k-sigma", pca.k_sigma, "pca: cut at this many standard deviations")
      ->check(kNonNegative)->capture_default_str();
  c.add_option("--pca-i0", pca.first_test, "pca: frames of a segment before the first test")
      ->check(kFrames)->capture_default_str();
  c.add_option("--ppca-k", ppca.initial_frames, "ppca: frames of the first model")
      ->check(CLI::Range(2, kMaxDurationFrames))->capture_default_str();
  c.add_option("--ppca-t", ppca.window, "ppca: frames scored after the model")
      ->check(CLI::Range(2, kMaxDurationFrames))->capture_default_str();
  c.add_option("--ppca-step", ppca.step, "ppca: frames the model grows by")
      ->check(CLI::Range(1, kMaxDurationFrames))->capture_default_str();
  c.add_option("--ppca-tau", ppca.tau, "ppca: variance fraction the r directions keep")
      ->check(kFraction)->capture_default_str();
  c.add_option("--ppca-r-fraction", ppca.peak_fraction,
               "ppca: a peak of H rises and falls this fraction of its range since the last cut")
      ->check(kNonNegative)->capture_default_str();
  c.add_option("--ppca-r-min", ppca.min_rise_per_dim,
               "ppca: ... and at least this many times the pose dimension")
      ->check(kNonNegative)->capture_default_str();
}

}  // namespace

void SegmenterOptions::add_to(CLI::App& c) {
  SegmenterParams& p = params_;
  c.add_option("--method", method_,
               "change detector: recurrence | divergence | paper (or double: the paper's, as a "
               "stream) | paper-whole-take (its steps over the whole take; offline only); or a "
               "whole other segmenter: pca | ppca (Barbic et al. 2004)")
      ->capture_default_str();
  c.add_option("--window", p.divergence.window, "divergence: frames in each window")
      ->check(CLI::Range(2, 100000))->capture_default_str();
  c.add_option("--threshold", p.divergence.threshold,
               "divergence: peak threshold, nats per dimension")
      ->check(kNonNegative)->capture_default_str();
  c.add_option("--shrinkage", p.divergence.shrinkage,
               "divergence: covariance shrinkage towards the diagonal")
      ->check(kFraction)->capture_default_str();
  c.add_option("--before", p.recurrence.before, "recurrence: frames of the window before")
      ->capture_default_str()->check(kPositiveFrames);
  c.add_option("--after", p.recurrence.after, "recurrence: frames of the window after (look-ahead)")
      ->capture_default_str()->check(kPositiveFrames);
  c.add_option("--sample-step", p.recurrence.step, "recurrence: compare every Nth frame's pose")
      ->capture_default_str()->check(kPositiveFrames);
  c.add_option("--exclusion", p.recurrence.exclusion,
               "recurrence: frames apart before two poses of one window are neighbours")
      ->capture_default_str()->check(kFrames);
  c.add_option("--path-exclusion", p.recurrence.path_exclusion,
               "recurrence: path length (radians and metres) the motion must cover between two "
               "poses of one window before they are neighbours (0: time alone)")
      ->capture_default_str()->check(kNonNegative);
  c.add_option("--mirror", p.recurrence.mirror, "recurrence: left-right mirrored poses match")
      ->capture_default_str();
  c.add_option("--recurrence-threshold", p.recurrence.threshold,
               "recurrence: peak threshold (across / within nearest-pose distance)")
      ->check(kNonNegative)->capture_default_str();
  c.add_option("--confirmation", p.recurrence.confirmation,
               "recurrence: frames with no higher score before a stream refines a peak (0: when "
               "final, min-segment - 1)")
      ->check(kFrames)->capture_default_str();
  c.add_option("--pending", p.recurrence.pending,
               "recurrence: frames either side of a peak that refinement may move it")
      ->check(kFrames)->capture_default_str();
  c.add_option("--pending-before", p.recurrence.pending_before,
               "recurrence: frames before a peak its pending region may reach back (0 = --pending)")
      ->check(kFrames)->capture_default_str();
  c.add_option("--q", p.ccf.ppca.q, "PPCA principal directions kept (eq. 11)")
      ->check(CLI::Range(1, kFeatureDims - 1))->capture_default_str();
  c.add_option("--scatter-over-frames", p.ccf.ppca.scatter_over_frames,
               "divide eq. (8)'s A^T A by the frame count")->capture_default_str();
  c.add_option("--sigma", p.ccf.sigma, "Gaussian smoothing sigma, frames (eq. 13)")
      ->check(kPositiveFrames)->capture_default_str();
  c.add_option("--ppca-window", p.ccf.ppca_window, "paper: frames of the sliding PPCA")
      ->check(CLI::Range(24, kMaxDurationFrames))->capture_default_str();
  c.add_option("--normalise-window", p.ccf.normalise_window,
               "paper: frames whose CCF range sets the [0, 180] normalisation")
      ->check(kPositiveFrames)->capture_default_str();
  c.add_option("--resolve-every", p.ccf.resolve_every,
               "paper: frames between re-solves of the sliding PPCA's eigenvectors")
      ->check(kPositiveFrames)->capture_default_str();
  c.add_option("--tval", p.coarse.tval, "coarse-segmentation threshold on [0, 180]")
      ->check(kNonNegative)->capture_default_str();
  c.add_option("--run-test", run_test_, "coarse test: std | deviation | literal")
      ->capture_default_str();
  c.add_option("--min-segment", p.coarse.min_segment, "shortest segment, frames")
      ->check(kFrames)->capture_default_str();
  c.add_option("--hysteresis", p.coarse.hysteresis, "extremum confirmation on [0, 180]")
      ->check(kNonNegative)->capture_default_str();
  c.add_option("--pair-gap", p.regions.pair_gap, "pair angle/distance boundaries within, frames")
      ->check(kFrames)->capture_default_str();
  c.add_option("--keep-unpaired", p.regions.keep_unpaired,
               "keep boundaries only one feature set finds")->capture_default_str();
  c.add_option("--refine", refine_, "pending-region refinement: halves | likelihood | nearest | none")
      ->capture_default_str();
  c.add_option("--components", p.refine.gmm.components, "GMM components M")
      ->check(CLI::Range(1, 100))->capture_default_str();
  c.add_option("--gmm-iterations", p.refine.gmm.max_iterations, "EM iterations at most")
      ->check(kPositive)->capture_default_str();
  c.add_option("--gmm-tolerance", p.refine.gmm.tolerance, "EM stop: mean log-likelihood gain")
      ->check(kNonNegative)->capture_default_str();
  c.add_option("--covariance-floor", p.refine.gmm.covariance_floor,
               "refinement's GMM covariance floor, relative to the data variance")
      ->check(kNonNegative)->capture_default_str();
  c.add_option("--seed", p.refine.gmm.seed, "k-means++ seed")
      ->check(kNonNegative)->capture_default_str();
  c.add_option("--gmm-context", p.refine.context,
               "confidence-region frames nearest the pending region that train a GMM (0 = all)")
      ->check(kFrames)->capture_default_str();
  c.add_option("--split-motion-lag", p.refine.motion_lag,
               "nearest split: compare each pose with its change over this many frames (0 = poses only)")
      ->check(kFrames)->capture_default_str();
  c.add_option("--split-motion-weight", p.refine.motion_weight,
               "nearest split: the weight of that change beside the pose")
      ->check(kNonNegative)->capture_default_str();
  c.add_option("--min-divergence", p.verify.min_divergence,
               "merge neighbouring segments whose GMMs diverge less (nats/frame; 0 = off)")
      ->check(kNonNegative)->capture_default_str();
  c.add_option("--divergence-floor", p.verify.covariance_floor,
               "the merge's GMM covariance floor, relative to each segment's variance")
      ->check(kNonNegative)->capture_default_str();
  c.add_option("--divergence-step", p.verify.sample_step,
               "the merge's GMMs fit every Nth frame of each segment")
      ->check(kPositiveFrames)->capture_default_str();
  c.add_option("--min-novelty", p.verify.min_novelty,
               "keep a boundary only where the recurrence score reaches this nearby (0 = off)")
      ->check(kNonNegative)->capture_default_str();
  add_barbic_options(c, p.pca, p.ppca);
}

SegmenterParams SegmenterOptions::params() const {
  SegmenterParams p = params_;
  try {
    p.method = parse_method(method_);
    p.coarse.test = parse_run_test(run_test_);
    p.refine.mode = parse_refine_mode(refine_);
  } catch (const std::invalid_argument& e) {
    throw CLI::ValidationError(e.what());
  }
  return p;
}

void add_stream_options(CLI::App& command, StreamParams& stream) {
  const std::string history_help =
      "frames of features kept for refinement; at least what refining a boundary models (" +
      std::to_string(minimum_history(StreamParams{})) + " with the defaults at 120 fps)";
  command.add_option("--history", stream.history, history_help)
      ->check(CLI::Range(1, kMaxDurationFrames))->capture_default_str();
  command.add_option("--stable-frames", stream.stable_frames,
                     "S: frames without a new boundary before refining (0 = --min-segment)")
      ->check(kFrames)->capture_default_str();
  command.add_option("--min-side", stream.min_side,
                     "L: frames each side needs before refining, the right then again at "
                     "--gmm-context (0 = --min-segment)")
      ->check(kFrames)->capture_default_str();
  command.add_option("--refine-delay", stream.refine_delay,
                     "frames from deciding a refinement to its event")
      ->check(kFrames)->capture_default_str();
}

void report_clipped_refinements(std::ostream& out, const std::string& name, std::uint64_t clipped,
                                int history) {
  if (clipped == 0) return;
  out << "mocapseg: " << name << ": " << clipped
      << (clipped == 1 ? " refinement modelled fewer frames than its neighbourhood holds"
                       : " refinements modelled fewer frames than their neighbourhoods hold")
      << ": a change waited longer for the next one to settle than the history (--history "
      << history << ") reaches back; a longer history gives such boundaries their full context\n";
}

std::string take_name(const std::string& motion_path) {
  return std::filesystem::path(motion_path).stem().string();
}

}  // namespace mocapseg::cli
