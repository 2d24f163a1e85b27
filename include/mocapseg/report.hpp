// Output formats of a segmentation: the JSON object and CSV rows the CLI prints.
#pragma once

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>

#include "mocapseg/segmenter.hpp"

namespace mocapseg {

/// {"take", "frames", "fps", "segments": [{"start", "end"}], "boundaries", "confidence",
///  "pending", "candidates": {"angle", "distance"} (each the candidates' frames), "params"} with
///  0-based inclusive frames.
[[nodiscard]] nlohmann::json segmentation_json(const std::string& take, double fps,
                                               const Segmentation& result,
                                               const nlohmann::json& params);

/// [{"start": s, "end": e}, ...]: the segments array every output (segment, stream, replay) uses.
[[nodiscard]] nlohmann::json segments_json(const std::vector<Interval>& segments);

/// One line per segment: take,segment,start,end,frames (0-based inclusive frames).
void write_segments_csv(std::ostream& out, const std::string& take,
                        const std::vector<Interval>& segments);

/// Reads the "segments" array of a segmentation JSON object back (for `mocapseg eval`). Throws
/// std::invalid_argument naming the entry that is not {"start": s, "end": e} of frame numbers.
[[nodiscard]] std::vector<Interval> segments_from_json(const nlohmann::json& object);

/// `value` as a frame number or count: a whole number from `low` that an int holds. Throws
/// std::invalid_argument saying what `what` is and what it got.
[[nodiscard]] int frame_from_json(const nlohmann::json& value, const std::string& what,
                                  int low = 0);

/// `json` as text, with any invalid UTF-8 (a take named by a file or a capture system's
/// trigger) replaced rather than thrown on: every JSON output goes through it.
template <class Json>
[[nodiscard]] std::string json_text(const Json& json, int indent = -1) {
  return json.dump(indent, ' ', false, Json::error_handler_t::replace);
}

}  // namespace mocapseg
