// The wire format every sink shares: one JSON object per line, the same bytes on stdout, in the
// event log and on every TCP client, so a consumer can switch transports without a new parser.
//   {"seq", "type", "id", "frame", "emitted_at", "pending": [a, b], "take", "captured_at",
//    "emitted_wall"}            (an "end" line adds "frames")
// "seq" is assigned by EventFanout, monotonic per process from 1; `since <seq>` refers to it.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "mocapseg/streaming.hpp"

namespace mocapseg::sinks {

struct OutgoingEvent {
  std::uint64_t seq = 0;
  std::string line;  ///< one JSON object, no trailing newline
};

/// Sinks share one immutable copy of each line: N clients must not mean N copies.
using EventPtr = std::shared_ptr<const OutgoingEvent>;

/// The line for `event` of take `take`, emitted at wall-clock time `emitted_wall_s` (seconds since
/// the Unix epoch). `seq` 0 leaves "seq" out: EventFanout::publish stamps it.
[[nodiscard]] std::string event_line(const BoundaryEvent& event, const std::string& take,
                                     double emitted_wall_s, std::uint64_t seq = 0);

/// Inserts "seq" as the first key of a JSON object line that has none (string splice, not a
/// re-serialisation: this runs on the publisher's thread).
[[nodiscard]] std::string stamp_seq(std::string line, std::uint64_t seq);

/// Seconds since the Unix epoch, for `emitted_wall`.
[[nodiscard]] double wall_clock_seconds() noexcept;

}  // namespace mocapseg::sinks
