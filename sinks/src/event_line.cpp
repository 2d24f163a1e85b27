#include "mocapseg/sinks/event_line.hpp"

#include <chrono>

#include <nlohmann/json.hpp>

namespace mocapseg::sinks {

std::string event_line(const BoundaryEvent& event, const std::string& take, double emitted_wall_s,
                       std::uint64_t seq) {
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
  // The end event carries no boundary; its frame count is what a consumer wants (OSC /end sends
  // it).
  if (event.type == EventType::end) j["frames"] = event.emitted_at + 1;
  // replace: a take name with invalid UTF-8 must not throw on the segmenter's thread.
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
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
