#include "mocapseg/sinks/event_line.hpp"

#include <chrono>
#include <stdexcept>

#include "mocapseg/report.hpp"

namespace mocapseg::sinks {

std::string event_line(const BoundaryEvent& event, const std::string& take, double emitted_wall_s,
                       std::uint64_t seq) {
  if (event.type == EventType::end)
    throw std::invalid_argument("event_line: the end of take " + take + " is end_line's");
  // ordered_json: keys in the documented order, so a human reading the log sees seq and type first.
  nlohmann::ordered_json j;
  if (seq != 0) j["seq"] = seq;
  j["type"] = to_string(event.type);
  j["id"] = event.id;
  j["frame"] = event.frame;
  j["emitted_at"] = event.emitted_at;
  j["pending"] = {event.pending.start, event.pending.end};
  j["take"] = take;
  j["captured_at"] = event.captured_at;
  j["emitted_wall"] = emitted_wall_s;
  return json_text(j);  // a take name with invalid UTF-8 must not throw on the segmenter's thread
}

std::string end_line(const TakeEnd& end) {
  nlohmann::ordered_json j;
  j["type"] = "end";
  j["take"] = end.take;
  j["frames"] = end.frames;
  j["fps"] = end.fps;
  j["dropped"] = end.dropped;
  j["segments"] = segments_json(end.segments);
  j["params"] = end.params;
  return json_text(j);  // a take name with invalid UTF-8 must not throw on the segmenter's thread
}

std::string stamp_seq(std::string line, std::uint64_t seq) {
  if (line.empty() || line.front() != '{') return line;  // not an object: leave it alone
  std::string key = "\"seq\":" + std::to_string(seq);
  if (line.size() > 1 && line[1] != '}') key += ',';
  line.insert(1, key);
  return line;
}

double wall_clock_seconds() noexcept {
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  return std::chrono::duration<double>(now).count();
}

}  // namespace mocapseg::sinks
