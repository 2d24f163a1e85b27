// libFuzzer target: the USB frame decoder on arbitrary bytes, pushed in chunks whose sizes the
// input picks (so packets split across transfers are exercised), for a 5-channel skeleton. No
// input may crash it, and its documented invariants must hold: sequence numbers of handed-out
// frames strictly increase, each frame has the skeleton's channel count, and a good frame's
// bytes re-encode to a packet the decoder accepts with the same values.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <vector>

#include "mocapseg/drivers/usb_protocol.hpp"

namespace {

constexpr int kChannels = 5;

void require(bool condition) {
  if (!condition) std::abort();  // reported by libFuzzer as a crash, with the input saved
}

void check_reencoding(const mocapseg::drivers::UsbFrame& frame) {
  std::vector<float> values(frame.channels.begin(), frame.channels.end());
  std::vector<std::uint8_t> packet;
  // The check is on the channels; the time only has to fit a uint64 again. A device time near
  // 2^64 us rounds up to 2^64 as a double, so it is held at the largest double below 2^64.
  constexpr double kLargestBelow2To64 = 18446744073709549568.0;
  const double micros = std::min(frame.device_time * 1e6 + 0.5, kLargestBelow2To64);
  mocapseg::drivers::encode_usb_frame(static_cast<std::uint32_t>(frame.sequence),
                                      static_cast<std::uint64_t>(micros), values, packet);
  mocapseg::drivers::UsbFrameDecoder again(kChannels);
  int decoded = 0;
  again.feed(packet, [&](const mocapseg::drivers::UsbFrame& copy) {
    ++decoded;
    for (std::size_t i = 0; i < values.size(); ++i)
      require(std::memcmp(&copy.channels[i], &frame.channels[i], sizeof(double)) == 0);
  });
  require(decoded == 1);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  mocapseg::drivers::UsbFrameDecoder decoder(kChannels);
  // The first byte picks the chunk size (1 .. 256 bytes): split packets and whole ones.
  const std::size_t chunk = size > 0 ? std::size_t{data[0]} + 1 : 1;
  std::span<const std::uint8_t> bytes(data, size);
  std::int64_t last_sequence = -1;
  std::int64_t handed_out = 0;
  while (!bytes.empty()) {
    const auto piece = bytes.first(std::min(chunk, bytes.size()));
    bytes = bytes.subspan(piece.size());
    decoder.feed(piece, [&](const mocapseg::drivers::UsbFrame& frame) {
      require(frame.channels.size() == kChannels);
      require(frame.sequence > last_sequence);
      last_sequence = frame.sequence;
      ++handed_out;
      if (handed_out <= 4) check_reencoding(frame);
    });
  }
  const auto& counters = decoder.counters();
  require(counters.frames == handed_out);
  require(counters.garbage_bytes <= static_cast<std::int64_t>(size));
  return 0;
}
