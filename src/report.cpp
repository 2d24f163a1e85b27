#include "mocapseg/report.hpp"

#include <cstdint>
#include <limits>
#include <stdexcept>

namespace mocapseg {

namespace {

nlohmann::json intervals_json(const std::vector<Interval>& intervals) {
  nlohmann::json list = nlohmann::json::array();
  for (const Interval& i : intervals) list.push_back({i.start, i.end});
  return list;
}

nlohmann::json candidates_json(const std::vector<Candidate>& candidates) {
  nlohmann::json list = nlohmann::json::array();
  for (const Candidate& c : candidates) list.push_back(c.frame);
  return list;
}

}  // namespace

nlohmann::json segments_json(const std::vector<Interval>& segments) {
  nlohmann::json list = nlohmann::json::array();
  for (const Interval& s : segments) list.push_back({{"start", s.start}, {"end", s.end}});
  return list;
}

nlohmann::json segmentation_json(const std::string& take, double fps, const Segmentation& result,
                                 const nlohmann::json& params) {
  const nlohmann::json segments = segments_json(result.segments);
  std::vector<Interval> pending;
  for (const PendingRegion& p : result.regions.pending) pending.push_back(p.frames);
  return {{"take", take},
          {"frames", result.frames},
          {"fps", fps},
          {"segments", segments},
          {"boundaries", result.boundaries},
          {"confidence", intervals_json(result.regions.confidence)},
          {"pending", intervals_json(pending)},
          {"candidates",
           {{"angle", candidates_json(result.angle_candidates)},
            {"distance", candidates_json(result.distance_candidates)}}},
          {"params", params}};
}

void write_segments_csv(std::ostream& out, const std::string& take,
                        const std::vector<Interval>& segments) {
  out << "take,segment,start,end,frames\n";
  for (std::size_t i = 0; i < segments.size(); ++i)
    out << take << ',' << i << ',' << segments[i].start << ',' << segments[i].end << ','
        << segments[i].length() << '\n';
}

std::vector<Interval> segments_from_json(const nlohmann::json& object) {
  if (!object.is_object() || !object.contains("segments") || !object["segments"].is_array())
    throw std::invalid_argument("expected a JSON object with a \"segments\" array");
  std::vector<Interval> segments;
  for (std::size_t i = 0; i < object["segments"].size(); ++i) {
    const nlohmann::json& s = object["segments"][i];
    const std::string what = "segments[" + std::to_string(i) + "]";
    if (!s.is_object() || !s.contains("start") || !s.contains("end"))
      throw std::invalid_argument(what + ": expected {\"start\": s, \"end\": e}, got " +
                                  json_text(s));
    segments.push_back(
        {frame_from_json(s["start"], what + ".start"), frame_from_json(s["end"], what + ".end")});
  }
  return segments;
}

int frame_from_json(const nlohmann::json& value, const std::string& what, int low) {
  if (value.is_number_integer()) {
    // Read as the wider of the two integer types nlohmann keeps, so neither wraps.
    const bool fits = value.is_number_unsigned()
                          ? value.get<std::uint64_t>() <= std::numeric_limits<int>::max()
                          : value.get<std::int64_t>() <= std::numeric_limits<int>::max();
    if (fits && value.get<std::int64_t>() >= low) return value.get<int>();
  }
  throw std::invalid_argument(what + " must be a whole number from " + std::to_string(low) +
                              ", got " + json_text(value));
}

}  // namespace mocapseg
