// The per-take files an editing tool imports: the segments as JSON and as CSV (0-based frames,
// start and end inclusive), and each segment cut out as its own AMC clip. `--out` and `--clips`
// write them at take end; the live view serves the same sidecar bytes.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mocapseg/acclaim.hpp"
#include "mocapseg/types.hpp"

namespace mocapseg::sinks {

[[nodiscard]] std::string sidecar_json(const std::string& take, double fps,
                                       const std::vector<Interval>& segments,
                                       const nlohmann::json& params);
[[nodiscard]] std::string sidecar_csv(const std::string& take, double fps,
                                      const std::vector<Interval>& segments);

/// Writes <folder>/<take>.segments.json and .csv (creating the folder); throws if it cannot.
void write_sidecars(const std::string& folder, const std::string& take, double fps,
                    const std::vector<Interval>& segments, const nlohmann::json& params);

/// Writes each segment of a take as its own AMC motion of `skeleton`,
/// <folder>/<take>.segment-<k>.amc (k from 0, the sidecars' segment number; frames renumbered
/// from 1), cut from `rows`, the take's frames (creating the folder). Returns the paths, in
/// segment order. Throws std::invalid_argument when a segment lies outside `rows`,
/// std::runtime_error naming the file when it cannot be written.
std::vector<std::string> write_clips(const std::string& folder, const std::string& take,
                                     const Skeleton& skeleton, const ChannelRows& rows,
                                     const std::vector<Interval>& segments);

}  // namespace mocapseg::sinks
