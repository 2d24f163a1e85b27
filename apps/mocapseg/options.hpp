// Command-line options shared by the subcommands: the take to read and every segmenter parameter.
#pragma once

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdint>
#include <ostream>
#include <string>

#include "mocapseg/replay/replay_driver.hpp"
#include "mocapseg/segmenter.hpp"
#include "mocapseg/streaming.hpp"

namespace mocapseg::cli {

/// A finite number at least `low` (and above it when `strict`) and at most `high`, its error
/// saying so in those words: CLI11's NonNegativeNumber and PositiveNumber print their range's
/// upper end, the largest double written out in full, and its Range lets NaN through.
/// `name` is what --help shows after the type.
CLI::Validator at_least(double low, bool strict, double high = HUGE_VAL,
                        const std::string& name = "");
/// Numbers of 0 and more, and above 0: the checks of counts, thresholds and rates.
inline const CLI::Validator kNonNegative = at_least(0.0, false);
inline const CLI::Validator kPositive = at_least(0.0, true);
/// A frame-count parameter: a duration of 0 or more (above 0) frames, at most
/// kMaxDurationFrames.
inline const CLI::Validator kFrames = at_least(0.0, false, kMaxDurationFrames, "FRAMES");
inline const CLI::Validator kPositiveFrames = at_least(0.0, true, kMaxDurationFrames, "FRAMES");
/// A fraction, from 0 to 1.
inline const CLI::Validator kFraction = at_least(0.0, false, 1.0, "FRACTION");
/// A power of two (a ring's capacity).
inline const CLI::Validator kPowerOfTwo(
    [](std::string& value) -> std::string {
      unsigned long long number = 0;
      if (CLI::detail::lexical_cast(value, number) && number > 0 && (number & (number - 1)) == 0)
        return {};
      return "must be a power of two (1024, 2048, ...), got " + value;
    },
    "POWER OF TWO");

/// Take name from a motion file's path: "../x/13_30.amc" -> "13_30".
[[nodiscard]] std::string take_name(const std::string& motion_path);

/// One take, its files as the flags give them (replay::read_take reads them).
struct TakeOptions : replay::TakeFiles {
  [[nodiscard]] bool given() const { return !bvh.empty() || (!asf.empty() && !amc.empty()); }
  /// Throws CLI::ValidationError unless given().
  void require() const {
    if (!given()) throw CLI::ValidationError("give a take: --asf and --amc, or --bvh");
  }
  [[nodiscard]] std::string name() const { return take_name(bvh.empty() ? amc : bvh); }
};

/// The option --clips DIR, for the commands that cut a take's segments into clips.
inline void add_clips_option(CLI::App& command, std::string& folder) {
  command.add_option("--clips", folder,
                     "write each segment as its own clip, <take>.segment-<k>.amc (or .bvh), here "
                     "(replay and live: each as soon as both its boundaries are refined)");
}

/// --asf, --amc and --bvh (which excludes the other two), and --fps. A command that needs a
/// take checks TakeOptions::given() (load_take does).
void add_take_files(CLI::App& command, TakeOptions& take);
/// The files and --frames: the offline commands' take.
void add_take_options(CLI::App& command, TakeOptions& take);

/// Binds every SegmenterParams field to a flag; defaults are the struct's (the paper's) values.
class SegmenterOptions {
 public:
  void add_to(CLI::App& command);
  /// Converts the string-valued options; throws CLI::ValidationError on a bad name.
  [[nodiscard]] SegmenterParams params() const;

 private:
  SegmenterParams params_;
  std::string method_ = to_string(SegmenterParams{}.method);
  std::string run_test_ = to_string(CoarseParams{}.test);
  std::string refine_ = to_string(RefineParams{}.mode);
};

/// Binds the streaming parameters (window, cadence, history, S, L, context).
void add_stream_options(CLI::App& command, StreamParams& stream);
/// Tells `out` (stderr) when the history clipped refinements of the take `name`
/// (StreamingSegmenter::refinements_clipped), so that the user can raise --history.
void report_clipped_refinements(std::ostream& out, const std::string& name, std::uint64_t clipped,
                                int history);

}  // namespace mocapseg::cli
