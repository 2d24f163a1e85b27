// The per-take files an editing tool imports: the segments as JSON and as CSV (0-based frames,
// start and end inclusive), and each segment cut out as its own motion clip. `--out` and `--clips`
// write them at take end; the live view serves the same sidecar bytes.
#pragma once

#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mocapseg/acclaim.hpp"
#include "mocapseg/bvh.hpp"
#include "mocapseg/types.hpp"

namespace mocapseg::sinks {

[[nodiscard]] std::string sidecar_json(const std::string& take, double fps,
                                       const std::vector<Interval>& segments,
                                       const nlohmann::json& params);
[[nodiscard]] std::string sidecar_csv(const std::string& take, double fps,
                                      const std::vector<Interval>& segments);

/// `take` as one file name, for the files named after it (sidecars, clips, downloads): every '/',
/// '\\', '"' and control character (NUL among them) becomes '_', and so does each dot of a name
/// of dots only ("." or ".."); an empty name becomes "take". So a take's files stay in their
/// folder whatever its name, and the name needs no quoting in an HTTP header.
[[nodiscard]] std::string take_file_name(std::string take);

/// Writes <folder>/<take>.segments.json and .csv (creating the folder), each named by
/// take_file_name(take) and written whole or not at all, as write_clip writes a clip; throws
/// std::runtime_error naming the file that cannot be written.
void write_sidecars(const std::string& folder, const std::string& take, double fps,
                    const std::vector<Interval>& segments, const nlohmann::json& params);

/// How a take's frames are written as a motion file: its extension and its writer.
struct ClipFormat {
  std::string extension;  ///< "amc" or "bvh"
  std::function<void(std::ostream&, const Eigen::Ref<const ChannelRows>&)> write;
};
/// AMC motions of `skeleton` (write_amc): read them with the take's ASF.
[[nodiscard]] ClipFormat amc_clips(const Skeleton& skeleton);
/// BVH files with the take's own hierarchy (write_bvh).
[[nodiscard]] ClipFormat bvh_clips(BvhLayout layout);

/// <folder>/<take>.segment-<k>.<ext>: segment k's clip (k from 0, the sidecars' segment number),
/// the take named by take_file_name(take).
[[nodiscard]] std::string clip_path(const std::string& folder, const std::string& take,
                                    const ClipFormat& format, std::size_t k);

/// Throws std::invalid_argument, naming the take, unless `segment` is a non-empty run of a
/// take's `frames` frames.
void require_clip_within(const std::string& take, Eigen::Index frames, const Interval& segment);

/// Writes `frames` (one segment's, renumbered from 1) to `path`, the folder existing: first to
/// <path>.partial, then renamed over `path`, so that a tool watching the folder never reads a
/// half-written clip, and a failed write leaves the clip's previous version. Throws
/// std::runtime_error naming the file when it cannot be written.
void write_clip(const std::string& path, const ClipFormat& format,
                const Eigen::Ref<const ChannelRows>& frames);

/// Writes each segment of a take as its own motion file, clip_path(folder, take, format, k),
/// cut from `rows`, the take's frames (creating the folder). Returns the paths, in segment
/// order. Throws std::invalid_argument when a segment lies outside `rows`, std::runtime_error
/// naming the file when it cannot be written.
std::vector<std::string> write_clips(const std::string& folder, const std::string& take,
                                     const ClipFormat& format,
                                     const Eigen::Ref<const ChannelRows>& rows,
                                     const std::vector<Interval>& segments);

}  // namespace mocapseg::sinks
