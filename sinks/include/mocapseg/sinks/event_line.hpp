// The wire format every sink shares: one JSON object per line, the same bytes on stdout, in the
// event log and on every TCP client, so a consumer can switch transports without a new parser.
//   {"seq", "type", "id", "frame", "emitted_at", "pending": [a, b], "take", "captured_at",
//    "emitted_wall"}            a boundary event (provisional, refined, retracted)
//   {"seq", "type": "end", "take", "frames", "fps", "dropped", "segments": [{"start", "end"}],
//    "params"}                  a take's last line: its whole segmentation
// "seq" is assigned by EventFanout, monotonic from 1 and continued by a process appending to an
// existing event log; `since <seq>` refers to it. `mocapseg stream` prints the same lines
// without "seq".
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mocapseg/streaming.hpp"

namespace mocapseg::sinks {

struct OutgoingEvent {
  std::uint64_t seq = 0;
  std::string line;  ///< one JSON object, no trailing newline
};

/// Sinks share one immutable copy of each line: N clients must not mean N copies.
using EventPtr = std::shared_ptr<const OutgoingEvent>;

/// The line for boundary `event` of take `take`, emitted at wall-clock time `emitted_wall_s`
/// (seconds since the Unix epoch). `seq` 0 leaves "seq" out: EventFanout::publish stamps it.
/// Throws std::invalid_argument for an end event: its line is end_line's, which has the take's
/// segmentation.
[[nodiscard]] std::string event_line(const BoundaryEvent& event, const std::string& take,
                                     double emitted_wall_s, std::uint64_t seq = 0);

/// What a take's end line says.
struct TakeEnd {
  std::string take;
  int frames = 0;        ///< frames segmented
  double fps = kCmuFps;  ///< the take's capture rate: what `eval` counts its frames at
  std::vector<Interval> segments;
  std::uint64_t dropped = 0;  ///< frames lost before the segmenter (the live ring's); 0 offline
  nlohmann::json params;      ///< the stream's parameters, to_json(StreamParams)
};

/// The "end" line of every take, whichever command segmented it (no "seq": see event_line).
[[nodiscard]] std::string end_line(const TakeEnd& end);

/// Inserts "seq" as the first key of a JSON object line that has none (string splice, not a
/// re-serialisation: this runs on the publisher's thread).
[[nodiscard]] std::string stamp_seq(std::string line, std::uint64_t seq);

/// Seconds since the Unix epoch, for `emitted_wall`.
[[nodiscard]] double wall_clock_seconds() noexcept;

}  // namespace mocapseg::sinks
