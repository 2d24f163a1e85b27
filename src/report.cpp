#include "mocapseg/report.hpp"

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
  for (const auto& s : object["segments"]) {
    if (!s.is_object() || !s.contains("start") || !s.contains("end"))
      throw std::invalid_argument("expected segments of the form {\"start\": s, \"end\": e}");
    segments.push_back({s["start"].get<int>(), s["end"].get<int>()});
  }
  return segments;
}

}  // namespace mocapseg
