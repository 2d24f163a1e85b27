#include "mocapseg/drivers/mvn_protocol.hpp"

#include <algorithm>
#include <bitset>
#include <cmath>
#include <stdexcept>

#include "byte_order.hpp"

namespace mocapseg::drivers::mvn {

namespace {

constexpr std::string_view kMagic = "MXTP";
constexpr std::string_view kPoseType = "02";
// Samples further back than this are a restarted sample counter, not late datagrams.
constexpr std::int32_t kReorderWindow = 120;
// Samples further ahead than this are a restarted (or corrupt) sample counter, not lost ones: an
// hour at 240 Hz, the highest of the rates the spec calls common (60 to 240 Hz). No take goes on
// through an hour without a pose, and a corrupt counter would otherwise report up to 2^31 lost.
constexpr std::int32_t kMaxLostSamples = 240 * 3600;
constexpr float kUnitTolerance = 0.01f;  // float32 quaternions are unit to ~1e-7; this is garbage

/// Serial-number difference: positive when `a` is after `b`, across the 32-bit wrap.
std::int32_t after(std::uint32_t a, std::uint32_t b) { return static_cast<std::int32_t>(a - b); }

/// Whether `sample` is of another count than `reference`: too far behind it to be reordered, or
/// too far ahead of it to be loss.
bool another_count(std::uint32_t sample, std::uint32_t reference) {
  const std::int32_t step = after(sample, reference);
  return step < -kReorderWindow || step > kMaxLostSamples;
}

bool plausible(const PoseItem& item) {
  float norm = 0;
  for (const float v : item.orientation) norm += v * v;
  for (const float v : item.position)
    if (!std::isfinite(v)) return false;
  return std::isfinite(norm) && std::abs(std::sqrt(norm) - 1.0f) < kUnitTolerance;
}

}  // namespace

std::string_view to_string(Rejection rejection) {
  switch (rejection) {
    case Rejection::none:
      return "ok";
    case Rejection::too_short:
      return "shorter than the 24-byte MXTP header";
    case Rejection::not_mxtp:
      return "no MXTP magic";
    case Rejection::unsupported_type:
      return "not a type 02 (quaternion pose) datagram";
    case Rejection::size_mismatch:
      return "payload size, item count and length disagree";
    case Rejection::bad_orientation:
      return "non-finite value or non-unit quaternion";
  }
  return "?";
}

Rejection decode_datagram(std::span<const std::uint8_t> bytes, Datagram& out) noexcept {
  if (bytes.size() < kHeaderBytes) return Rejection::too_short;
  const std::string_view id(reinterpret_cast<const char*>(bytes.data()), 6);
  if (!id.starts_with(kMagic)) return Rejection::not_mxtp;
  if (id.substr(4) != kPoseType) return Rejection::unsupported_type;
  BigEndianReader in(bytes.subspan(6));
  Header& h = out.header;
  h.sample = in.u32();
  const std::uint8_t counter = in.u8();
  h.datagram = counter & static_cast<std::uint8_t>(~kLastDatagram);
  h.last = (counter & kLastDatagram) != 0;
  h.items = in.u8();
  h.time_code = in.u32();
  h.character = in.u8();
  h.body_segments = in.u8();
  h.props = in.u8();
  h.finger_segments = in.u8();
  in.skip(2);
  const std::size_t payload = in.u16();
  if (payload != h.items * kItemBytes || bytes.size() != kHeaderBytes + payload)
    return Rejection::size_mismatch;
  for (std::size_t i = 0; i < h.items; ++i) {
    PoseItem& item = out.items[i];
    item.segment = in.i32();
    for (float& v : item.position) v = in.f32();
    for (float& v : item.orientation) v = in.f32();
    if (!plausible(item)) return Rejection::bad_orientation;
  }
  return Rejection::none;
}

std::string segment_id_problem(std::span<const PoseItem> items, std::int32_t max_id) {
  // A sample holds at most kMaxSampleItems segments, so no valid one has a higher id.
  const std::int32_t highest = std::min(max_id, static_cast<std::int32_t>(kMaxSampleItems));
  std::bitset<kMaxSampleItems + 1> seen;
  for (const PoseItem& item : items) {
    if (item.segment < 1 || item.segment > highest)
      return "segment id " + std::to_string(item.segment) + " outside 1.." +
             std::to_string(highest);
    const auto id = static_cast<std::size_t>(item.segment);
    if (seen.test(id)) return "segment " + std::to_string(item.segment) + " given twice";
    seen.set(id);
  }
  return {};
}

std::vector<std::vector<std::uint8_t>> encode_sample(const Header& header,
                                                     std::span<const PoseItem> items,
                                                     std::size_t items_per_datagram) {
  if (items_per_datagram == 0 || items_per_datagram > kMaxItems)
    throw std::invalid_argument("MVN: items per datagram " + std::to_string(items_per_datagram) +
                                " outside 1.." + std::to_string(kMaxItems));
  std::vector<std::vector<std::uint8_t>> datagrams;
  for (std::size_t first = 0; first < items.size() || first == 0; first += items_per_datagram) {
    const std::size_t n = std::min(items_per_datagram, items.size() - first);
    const bool last = first + n >= items.size();
    BigEndianWriter out;
    for (const char c : std::string_view("MXTP02")) out.u8(static_cast<std::uint8_t>(c));
    out.u32(header.sample);
    out.u8(static_cast<std::uint8_t>(datagrams.size() | (last ? kLastDatagram : 0u)));
    out.u8(static_cast<std::uint8_t>(n));
    out.u32(header.time_code);
    for (const std::uint8_t b : {header.character, header.body_segments, header.props,
                                 header.finger_segments, std::uint8_t{0}, std::uint8_t{0}})
      out.u8(b);
    out.u16(static_cast<std::uint16_t>(n * kItemBytes));
    for (const PoseItem& item : items.subspan(first, n)) {
      out.i32(item.segment);
      for (const float v : item.position) out.f32(v);
      for (const float v : item.orientation) out.f32(v);
    }
    datagrams.push_back(std::move(out).bytes());
    if (last) break;
  }
  return datagrams;
}

SampleAssembler::SampleAssembler() : items_(kMaxSampleItems) {}

void SampleAssembler::begin(std::uint32_t sample) noexcept {
  if (in_progress_) ++abandoned_;
  in_progress_ = true;
  current_ = sample;
  count_ = 0;
  seen_ = {};
  last_index_ = -1;
}

bool SampleAssembler::has(int index) const noexcept {
  const auto i = static_cast<std::size_t>(index);
  return (seen_[i / 64] >> (i % 64) & 1u) != 0;
}

SampleAssembler::Outcome SampleAssembler::add(const Datagram& datagram) noexcept {
  const Header& h = datagram.header;
  // A restarted count (a new MVN session) or a corrupt one: the samples before it say nothing
  // about this one. A sample being put together from the old count is abandoned.
  if (delivered_any_ && another_count(h.sample, delivered_)) delivered_any_ = false;
  if (in_progress_ && after(h.sample, current_) < -kReorderWindow) begin(h.sample);
  if (delivered_any_ && after(h.sample, delivered_) <= 0) {
    if (h.sample == delivered_) {
      ++duplicates_;
      return Outcome::duplicate;
    }
    ++late_;
    return Outcome::late;
  }
  if (in_progress_ && after(h.sample, current_) < 0) {
    ++late_;  // of a sample this one abandoned
    return Outcome::late;
  }
  if (!in_progress_ || h.sample != current_) begin(h.sample);
  if (has(h.datagram)) {
    ++duplicates_;
    return Outcome::duplicate;
  }
  if (count_ + h.items > items_.size()) {
    in_progress_ = false;  // counted as lost when a later sample completes
    return Outcome::oversized;
  }
  std::copy_n(datagram.items.begin(), h.items,
              items_.begin() + static_cast<std::ptrdiff_t>(count_));
  count_ += h.items;
  seen_[h.datagram / 64u] |= std::uint64_t{1} << (h.datagram % 64u);
  if (h.last) last_index_ = h.datagram;
  if (last_index_ < 0) return Outcome::partial;
  for (int i = 0; i <= last_index_; ++i)
    if (!has(i)) return Outcome::partial;
  if (delivered_any_) lost_ += after(h.sample, delivered_) - 1;
  delivered_any_ = true;
  delivered_ = h.sample;
  in_progress_ = false;
  return Outcome::complete;
}

}  // namespace mocapseg::drivers::mvn
