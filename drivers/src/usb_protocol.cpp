#include "mocapseg/drivers/usb_protocol.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace mocapseg::drivers {

namespace {

constexpr std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t value = i;
    for (int bit = 0; bit < 8; ++bit) value = (value >> 1) ^ ((value & 1u) ? 0xEDB88320u : 0u);
    table[i] = value;
  }
  return table;
}

constexpr std::array<std::uint32_t, 256> kCrcTable = make_crc_table();

// Byte by byte, so the wire format is little-endian whatever the host is.
template <typename T>
T load_le(const std::uint8_t* bytes) noexcept {
  T value = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) value |= static_cast<T>(T{bytes[i]} << (8 * i));
  return value;
}

template <typename T>
void store_le(T value, std::vector<std::uint8_t>& out) {
  for (std::size_t i = 0; i < sizeof(T); ++i)
    out.push_back(static_cast<std::uint8_t>(value >> (8 * i)));
}

}  // namespace

std::uint32_t crc32(std::span<const std::uint8_t> bytes) noexcept {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (const std::uint8_t byte : bytes) crc = (crc >> 8) ^ kCrcTable[(crc ^ byte) & 0xFFu];
  return crc ^ 0xFFFFFFFFu;
}

void encode_usb_frame(std::uint32_t sequence, std::uint64_t device_time_us,
                      std::span<const float> channels, std::vector<std::uint8_t>& out) {
  if (channels.size() > static_cast<std::size_t>(kUsbFrameMaxChannels))
    throw std::invalid_argument("usb frame: " + std::to_string(channels.size()) +
                                " channels, at most " + std::to_string(kUsbFrameMaxChannels));
  const std::size_t start = out.size();
  out.insert(out.end(), std::begin(kUsbFrameMagic), std::end(kUsbFrameMagic));
  out.push_back(kUsbFrameVersion);
  out.push_back(0);  // flags
  store_le(static_cast<std::uint16_t>(channels.size()), out);
  store_le(sequence, out);
  store_le(device_time_us, out);
  for (const float value : channels) store_le(std::bit_cast<std::uint32_t>(value), out);
  store_le(crc32(std::span(out).subspan(start)), out);
}

UsbFrameDecoder::UsbFrameDecoder(int channels)
    : channels_(channels), packet_bytes_(usb_frame_bytes(channels)) {
  if (channels <= 0 || channels > kUsbFrameMaxChannels)
    throw std::invalid_argument("usb frame decoder: channel count " + std::to_string(channels) +
                                " is not within 1.." + std::to_string(kUsbFrameMaxChannels));
  buffer_.resize(2 * packet_bytes_);
  values_.resize(static_cast<std::size_t>(channels));
}

std::size_t UsbFrameDecoder::push(std::span<const std::uint8_t> bytes) noexcept {
  if (begin_ > 0) {  // at most two packets' worth: cheaper than a ring's wrapped reads
    std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
  }
  const std::size_t count = std::min(bytes.size(), buffer_.size() - end_);
  if (count > 0) std::memcpy(buffer_.data() + end_, bytes.data(), count);
  end_ += count;
  return count;
}

bool UsbFrameDecoder::find_magic() noexcept {
  const auto* first = buffer_.data() + begin_;
  const auto* last = buffer_.data() + end_;
  const auto* found = std::search(first, last, std::begin(kUsbFrameMagic), std::end(kUsbFrameMagic));
  if (found == last) {
    // Keep a tail that may be the start of a magic split across pushes.
    found = last - std::min<std::size_t>(end_ - begin_, sizeof kUsbFrameMagic - 1);
    while (found != last && !std::equal(found, last, std::begin(kUsbFrameMagic))) ++found;
  }
  const auto skipped = static_cast<std::size_t>(found - first);
  counters_.garbage_bytes += static_cast<std::int64_t>(skipped);
  begin_ += skipped;
  return end_ - begin_ >= sizeof kUsbFrameMagic;
}

UsbFrameDecoder::Verdict UsbFrameDecoder::examine(const std::uint8_t* packet,
                                                  std::size_t available) noexcept {
  if (available < kUsbFrameHeaderBytes) return Verdict::need_more;
  const int channels = load_le<std::uint16_t>(packet + 6);
  if (packet[4] != kUsbFrameVersion || packet[5] != 0 || channels != channels_) {
    ++counters_.bad_header;
    if (packet[4] == kUsbFrameVersion && channels != channels_)
      counters_.last_bad_channels = channels;
    return Verdict::reject;
  }
  if (available < packet_bytes_) return Verdict::need_more;
  const std::size_t crc_at = packet_bytes_ - kUsbFrameCrcBytes;
  if (crc32({packet, crc_at}) != load_le<std::uint32_t>(packet + crc_at)) {
    ++counters_.bad_crc;
    return Verdict::reject;
  }
  return Verdict::frame;
}

bool UsbFrameDecoder::accept_sequence(std::uint32_t sequence) noexcept {
  if (!have_sequence_) {
    have_sequence_ = true;
    unwrapped_ = sequence;
  } else {
    const std::uint32_t ahead = sequence - last_sequence_;  // modulo 2^32: wraps are forward
    if (ahead == 0) {
      ++counters_.duplicates;
      return false;
    }
    if (ahead >= 0x80000000u) {
      ++counters_.late;  // its number was counted dropped when the gap was seen
      return false;
    }
    counters_.dropped += ahead - 1;
    unwrapped_ += ahead;
  }
  last_sequence_ = sequence;
  ++counters_.frames;
  return true;
}

bool UsbFrameDecoder::next(UsbFrame& frame) noexcept {
  while (find_magic()) {
    const std::uint8_t* packet = buffer_.data() + begin_;
    const Verdict verdict = examine(packet, end_ - begin_);
    if (verdict == Verdict::need_more) return false;
    if (verdict == Verdict::reject) {
      // Past the magic only: a false magic in garbage must not swallow a real packet after it.
      begin_ += sizeof kUsbFrameMagic;
      continue;
    }
    begin_ += packet_bytes_;
    bool finite = true;
    for (std::size_t i = 0; i < values_.size(); ++i) {
      values_[i] = std::bit_cast<float>(load_le<std::uint32_t>(packet + 20 + 4 * i));
      finite = finite && std::isfinite(values_[i]);
    }
    if (!finite) {
      ++counters_.bad_values;
      continue;
    }
    if (!accept_sequence(load_le<std::uint32_t>(packet + 8))) continue;
    frame.sequence = unwrapped_;
    frame.device_time = static_cast<double>(load_le<std::uint64_t>(packet + 12)) * 1e-6;
    frame.channels = values_;
    return true;
  }
  return false;
}

void UsbFrameDecoder::reset() noexcept {
  begin_ = end_ = 0;
  have_sequence_ = false;
}

}  // namespace mocapseg::drivers
