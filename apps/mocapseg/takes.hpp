// Reading takes for the offline commands: one take from its options, or every take of a suite file.
#pragma once

#include <string>
#include <vector>

#include "mocapseg/acclaim.hpp"
#include "mocapseg/bvh.hpp"
#include "mocapseg/features.hpp"
#include "mocapseg/replay/replay_driver.hpp"
#include "mocapseg/sinks/sidecar.hpp"
#include "options.hpp"

namespace mocapseg::cli {

/// A take read for an offline command: its files' contents, its name and its features.
struct LoadedTake : replay::RecordedTake {
  std::string name;
  TakeFeatures features;
};

/// How a take's clips are written (--clips): BVH with its own hierarchy when it came from one
/// (`bvh_layout` not empty), else AMC of its ASF skeleton.
[[nodiscard]] sinks::ClipFormat clip_format(const Skeleton& skeleton,
                                            const BvhLayout& bvh_layout);
/// Writes the clips of `segments` of a take read from its files, in the format it was read in,
/// into `folder` (sinks::write_clips), and says how many on stderr.
void write_take_clips(const std::string& folder, const LoadedTake& take,
                 const std::vector<Interval>& segments);

/// The motion's warnings (a truncated last frame) to stderr, one `mocapseg: warning:` line each.
void report_warnings(const Motion& motion);

/// Reads the skeleton and motion (replay::read_take: ASF/AMC or BVH, by flag), reports the
/// motion's warnings on stderr, computes the features. Throws CLI::ValidationError when `options`
/// name no take.
[[nodiscard]] LoadedTake load_take(const TakeOptions& options);

struct SuiteEntry {
  TakeOptions take;
  std::string truth;
};

/// A suite file: one take a line, `ASF AMC TRUTH`, paths relative to the file; '#' comments.
/// Throws std::runtime_error `path:line: ...` on a malformed line, or when it lists no take.
[[nodiscard]] std::vector<SuiteEntry> read_suite(const std::string& path);

/// The takes a multi-take command runs on: every take of `suite`, or the one of `take` (with
/// `truth`, when `needs_truth`). `take.frames` and `take.fps` apply to each (a suite names
/// files, not rates). Throws CLI::ValidationError naming `command` when neither is given.
[[nodiscard]] std::vector<SuiteEntry> selected_takes(const TakeOptions& take,
                                                     const std::string& truth,
                                                     const std::string& suite, bool needs_truth,
                                                     const std::string& command);

}  // namespace mocapseg::cli
