// Xsens MVN real-time network streaming, pose datagrams of type 02 (quaternion), as the public
// "MVN real-time network streaming protocol specification" (Xsens document MV0305P) lays them out.
// Everything is big-endian.
//
//   header, 24 bytes:  "MXTP02" (6)  sample counter u32  datagram counter u8 (bit 7: last
//                      datagram of the sample; bits 0-6: its index)  item count u8
//                      time code u32 (ms)  character id u8  body segments u8  props u8
//                      finger segments u8  reserved (2)  payload size u16
//   item, 32 bytes:    segment id i32  position x y z f32 (m)  orientation re i j k f32
//
// A sample (one pose of one character) larger than a datagram is split over several, sharing the
// sample counter. decode_datagram() is a pure function on bytes; SampleAssembler puts a sample
// together and counts what the network did to it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace mocapseg::drivers::mvn {

inline constexpr std::size_t kHeaderBytes = 24;
inline constexpr std::size_t kItemBytes = 32;
inline constexpr std::size_t kMaxItems = 255;  ///< the item count is one byte
inline constexpr std::uint8_t kLastDatagram = 0x80;
inline constexpr std::size_t kMaxSampleItems = 1024;  ///< MVN sends 23 segments + props + fingers
/// The highest segment id MVN streams: an id is the segment's index + 1, over 23 body segments,
/// up to 4 props and 40 finger segments (spec, "Segments" tables).
inline constexpr std::int32_t kMaxMvnSegmentId = 23 + 4 + 40;

struct Header {
  std::uint32_t sample = 0;
  std::uint8_t datagram = 0;  ///< index within the sample (bits 0-6 of the datagram counter)
  bool last = false;          ///< the sample's last datagram (bit 7)
  std::uint8_t items = 0;
  std::uint32_t time_code = 0;  ///< ms since the start of the recording
  std::uint8_t character = 0;
  std::uint8_t body_segments = 0;
  std::uint8_t props = 0;
  std::uint8_t finger_segments = 0;
};

struct PoseItem {
  std::int32_t segment = 0;
  std::array<float, 3> position{};
  std::array<float, 4> orientation{1, 0, 0, 0};  ///< re, i, j, k
};

struct Datagram {
  Header header;
  std::array<PoseItem, kMaxItems> items;  ///< the first header.items are set
};

enum class Rejection {
  none,
  too_short,         ///< fewer than 24 bytes
  not_mxtp,          ///< no "MXTP" magic
  unsupported_type,  ///< a message type other than 02
  size_mismatch,     ///< payload size, item count and datagram length disagree
  bad_orientation,   ///< a non-finite value or a quaternion far from unit length
};
[[nodiscard]] std::string_view to_string(Rejection rejection);

/// Decodes one datagram into `out`; on a rejection `out` is unspecified.
[[nodiscard]] Rejection decode_datagram(std::span<const std::uint8_t> bytes,
                                        Datagram& out) noexcept;

/// What makes a complete sample no pose, or "" when nothing does: a segment id outside
/// 1..`max_id` (MVN numbers segments from 1; the mapping says how many there are), or one given
/// twice (a sample holds one pose of each segment).
[[nodiscard]] std::string segment_id_problem(std::span<const PoseItem> items, std::int32_t max_id);

/// The datagrams of one sample, at most `items_per_datagram` items each (1..255); header.items,
/// datagram and last are set here. What MVN sends; the test senders use it.
[[nodiscard]] std::vector<std::vector<std::uint8_t>> encode_sample(const Header& header,
                                                                   std::span<const PoseItem> items,
                                                                   std::size_t items_per_datagram);

/// Reassembles samples from datagrams in arrival order, one sample at a time: a datagram of a
/// newer sample abandons an incomplete one. Counters follow the source's sample counter (with
/// wrap-around): `lost` samples never completed, `late` datagrams whose sample was completed or
/// abandoned, `duplicates`, `incomplete` samples that a newer one abandoned before all their
/// datagrams came (the one still being put together included). A sample counter more than 120
/// samples behind the last delivered one, or more than an hour's samples ahead of it, is a
/// restarted (or corrupt) count: neither late nor lost. Allocates once.
class SampleAssembler {
 public:
  enum class Outcome { partial, complete, late, duplicate, oversized };

  SampleAssembler();
  Outcome add(const Datagram& datagram) noexcept;
  /// After `complete`: the sample's items, in arrival order (each names its segment).
  [[nodiscard]] std::span<const PoseItem> items() const { return {items_.data(), count_}; }

  [[nodiscard]] std::int64_t lost() const { return lost_; }
  [[nodiscard]] std::int64_t late() const { return late_; }
  [[nodiscard]] std::int64_t duplicates() const { return duplicates_; }
  [[nodiscard]] std::int64_t incomplete() const { return abandoned_ + (in_progress_ ? 1 : 0); }

 private:
  void begin(std::uint32_t sample) noexcept;
  [[nodiscard]] bool has(int index) const noexcept;

  std::vector<PoseItem> items_;
  std::size_t count_ = 0;
  bool in_progress_ = false, delivered_any_ = false;
  std::uint32_t current_ = 0, delivered_ = 0;
  std::array<std::uint64_t, 2> seen_{};  // datagram indices 0..127 of the current sample
  int last_index_ = -1;
  std::int64_t lost_ = 0, late_ = 0, duplicates_ = 0, abandoned_ = 0;
};

}  // namespace mocapseg::drivers::mvn
