// The USB frame decoder on byte streams built from the layout published in docs/usb-protocol.md:
// one packet written out byte by byte from the table, then encoded streams that are split,
// corrupted, truncated, reordered and duplicated. Each decoded pose must equal what was encoded.
#include "mocapseg/drivers/usb_protocol.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string_view>
#include <vector>

namespace mocapseg::drivers {
namespace {

constexpr int kChannels = 3;

struct Sent {
  std::uint32_t sequence;
  std::vector<float> channels;
};

std::vector<float> pose(std::uint32_t sequence) {
  const float base = static_cast<float>(sequence);
  return {base * 0.5f, -base * 1.25f, 179.875f - base};
}

std::vector<std::uint8_t> packet(std::uint32_t sequence) {
  std::vector<std::uint8_t> bytes;
  encode_usb_frame(sequence, 1000ull * sequence, pose(sequence), bytes);
  return bytes;
}

struct Received {
  std::vector<std::int64_t> sequences;
  std::vector<std::vector<double>> channels;
  std::vector<double> device_times;
};

Received decode(UsbFrameDecoder& decoder, const std::vector<std::uint8_t>& stream,
                std::size_t chunk = 4096) {
  Received received;
  for (std::size_t at = 0; at < stream.size(); at += chunk) {
    const std::size_t count = std::min(chunk, stream.size() - at);
    decoder.feed(std::span(stream).subspan(at, count), [&](const UsbFrame& frame) {
      received.sequences.push_back(frame.sequence);
      received.channels.emplace_back(frame.channels.begin(), frame.channels.end());
      received.device_times.push_back(frame.device_time);
    });
  }
  return received;
}

void expect_poses(const Received& received, const std::vector<std::uint32_t>& sequences) {
  ASSERT_EQ(received.sequences.size(), sequences.size());
  for (std::size_t i = 0; i < sequences.size(); ++i) {
    EXPECT_EQ(received.sequences[i], sequences[i]);
    const std::vector<float> sent = pose(sequences[i]);
    const std::vector<double> expected(sent.begin(), sent.end());
    EXPECT_EQ(received.channels[i], expected) << "frame " << sequences[i];
    EXPECT_DOUBLE_EQ(received.device_times[i], 1e-3 * sequences[i]);
  }
}

TEST(UsbProtocol, Crc32HasThePublishedCheckValue) {
  const std::string_view check = "123456789";
  EXPECT_EQ(crc32({reinterpret_cast<const std::uint8_t*>(check.data()), check.size()}),
            0xCBF43926u);
}

TEST(UsbProtocol, DecodesAPacketWrittenFromTheByteTable) {
  // Sequence 0x01020304, device time 1.5 s, channels 1.0, -2.0, 90.0, written as the spec's
  // table says, not with the encoder.
  std::vector<std::uint8_t> bytes = {'M', 'C', 'S', 'G', 1, 0, 3, 0,     // magic, version,
                                     0x04, 0x03, 0x02, 0x01,             // flags, channels, seq
                                     0x60, 0xE3, 0x16, 0, 0, 0, 0, 0,    // 1 500 000 us
                                     0x00, 0x00, 0x80, 0x3F,             // 1.0f
                                     0x00, 0x00, 0x00, 0xC0,             // -2.0f
                                     0x00, 0x00, 0xB4, 0x42};            // 90.0f
  const std::uint32_t crc = crc32(bytes);
  for (int shift = 0; shift < 32; shift += 8) bytes.push_back(static_cast<std::uint8_t>(crc >> shift));
  ASSERT_EQ(bytes.size(), usb_frame_bytes(3));

  std::vector<std::uint8_t> encoded;
  encode_usb_frame(0x01020304u, 1'500'000u, std::vector<float>{1.0f, -2.0f, 90.0f}, encoded);
  EXPECT_EQ(encoded, bytes);

  UsbFrameDecoder decoder(3);
  const Received received = decode(decoder, bytes);
  ASSERT_EQ(received.sequences.size(), 1u);
  EXPECT_EQ(received.sequences[0], 0x01020304);
  EXPECT_EQ(received.channels[0], (std::vector<double>{1.0, -2.0, 90.0}));
  EXPECT_DOUBLE_EQ(received.device_times[0], 1.5);
}

TEST(UsbProtocol, DecodesEveryPoseWhateverTheTransferBoundaries) {
  std::vector<std::uint8_t> stream;
  std::vector<std::uint32_t> sequences;
  for (std::uint32_t s = 10; s < 40; ++s) {
    const auto bytes = packet(s);
    stream.insert(stream.end(), bytes.begin(), bytes.end());
    sequences.push_back(s);
  }
  for (const std::size_t chunk : {std::size_t{1}, std::size_t{7}, usb_frame_bytes(kChannels),
                                  std::size_t{512}}) {
    SCOPED_TRACE(chunk);
    UsbFrameDecoder decoder(kChannels);
    expect_poses(decode(decoder, stream, chunk), sequences);
    EXPECT_EQ(decoder.counters().dropped, 0);
    EXPECT_EQ(decoder.counters().garbage_bytes, 0);
  }
}

TEST(UsbProtocol, ResynchronisesOnTheMagicAfterGarbage) {
  // Garbage holding a partial magic and a false one ("MCSG" then a bad version).
  const std::vector<std::uint8_t> garbage = {0xFF, 'M', 'C', 0x00, 'M', 'C', 'S', 'G', 9, 9, 'M'};
  std::vector<std::uint8_t> stream;
  for (const std::uint32_t s : {1u, 2u, 3u}) {
    const auto bytes = packet(s);
    stream.insert(stream.end(), garbage.begin(), garbage.end());
    stream.insert(stream.end(), bytes.begin(), bytes.end());
  }
  for (const std::size_t chunk : {std::size_t{1}, std::size_t{5}, std::size_t{4096}}) {
    SCOPED_TRACE(chunk);
    UsbFrameDecoder decoder(kChannels);
    expect_poses(decode(decoder, stream, chunk), {1, 2, 3});
    EXPECT_EQ(decoder.counters().bad_header, 3);  // the false magic, each time
    EXPECT_EQ(decoder.counters().dropped, 0);
    EXPECT_GT(decoder.counters().garbage_bytes, 0);
  }
}

TEST(UsbProtocol, ABadCrcDropsThatPacketOnlyAndCountsItsFrameDropped) {
  std::vector<std::uint8_t> stream;
  for (std::uint32_t s = 1; s <= 5; ++s) {
    auto bytes = packet(s);
    if (s == 3) bytes[24] ^= 0x10;  // a flipped bit in a channel value
    stream.insert(stream.end(), bytes.begin(), bytes.end());
  }
  UsbFrameDecoder decoder(kChannels);
  expect_poses(decode(decoder, stream), {1, 2, 4, 5});
  EXPECT_EQ(decoder.counters().bad_crc, 1);
  EXPECT_EQ(decoder.counters().dropped, 1);
}

TEST(UsbProtocol, ANonFiniteValueDropsThatPacketOnlyAndCountsItsFrameDropped) {
  std::vector<std::uint8_t> stream;
  for (std::uint32_t s = 1; s <= 5; ++s) {
    std::vector<float> values = pose(s);
    if (s == 2) values[1] = std::numeric_limits<float>::quiet_NaN();
    if (s == 4) values[0] = -std::numeric_limits<float>::infinity();
    std::vector<std::uint8_t> bytes;
    encode_usb_frame(s, 1000ull * s, values, bytes);  // a valid CRC over a bad reading
    stream.insert(stream.end(), bytes.begin(), bytes.end());
  }
  UsbFrameDecoder decoder(kChannels);
  expect_poses(decode(decoder, stream), {1, 3, 5});
  EXPECT_EQ(decoder.counters().bad_values, 2);
  EXPECT_EQ(decoder.counters().bad_crc, 0);
  EXPECT_EQ(decoder.counters().dropped, 2);
}

TEST(UsbProtocol, SequenceGapsCountAsDroppedFramesAcrossTheWrap) {
  std::vector<std::uint8_t> stream;
  const std::vector<std::uint32_t> sent = {0xFFFFFFFDu, 0xFFFFFFFEu, 1u, 2u, 6u};
  for (const std::uint32_t s : sent) {
    const auto bytes = packet(s);
    stream.insert(stream.end(), bytes.begin(), bytes.end());
  }
  UsbFrameDecoder decoder(kChannels);
  const Received received = decode(decoder, stream);
  // 0xFFFFFFFF and 0 are missing at the wrap, then 3, 4 and 5.
  EXPECT_EQ(decoder.counters().dropped, 5);
  ASSERT_EQ(received.sequences.size(), 5u);
  EXPECT_EQ(received.sequences[2], 0x100000001);  // unwrapped past 2^32
  const std::vector<float> six = pose(6);
  EXPECT_EQ(received.channels[4], std::vector<double>(six.begin(), six.end()));
}

TEST(UsbProtocol, DuplicatedAndReorderedPacketsAreDiscardedNotDelivered) {
  std::vector<std::uint8_t> stream;
  for (const std::uint32_t s : {1u, 2u, 2u, 4u, 3u, 5u}) {
    const auto bytes = packet(s);
    stream.insert(stream.end(), bytes.begin(), bytes.end());
  }
  UsbFrameDecoder decoder(kChannels);
  expect_poses(decode(decoder, stream), {1, 2, 4, 5});
  EXPECT_EQ(decoder.counters().duplicates, 1);
  EXPECT_EQ(decoder.counters().late, 1);
  EXPECT_EQ(decoder.counters().dropped, 1);  // 3 missed its turn
}

TEST(UsbProtocol, ATruncatedPacketIsDroppedAndTheNextOneDecodes) {
  auto first = packet(1);
  first.resize(first.size() - 5);  // cut off inside its channels: the next magic is found
  std::vector<std::uint8_t> stream(first);
  const auto second = packet(2);
  stream.insert(stream.end(), second.begin(), second.end());
  UsbFrameDecoder decoder(kChannels);
  expect_poses(decode(decoder, stream), {2});
  EXPECT_EQ(decoder.counters().bad_crc, 1);

  // A stream that ends mid-packet hands out nothing until the rest arrives.
  UsbFrameDecoder waiting(kChannels);
  const auto whole = packet(7);
  EXPECT_TRUE(decode(waiting, {whole.begin(), whole.end() - 1}).sequences.empty());
  expect_poses(decode(waiting, {whole.end() - 1, whole.end()}), {7});
}

TEST(UsbProtocol, AWrongChannelCountIsNamedNotDecoded) {
  std::vector<std::uint8_t> stream;
  encode_usb_frame(1, 0, std::vector<float>(5, 1.0f), stream);
  UsbFrameDecoder decoder(kChannels);
  EXPECT_TRUE(decode(decoder, stream).sequences.empty());
  EXPECT_EQ(decoder.counters().bad_header, 1);
  EXPECT_EQ(decoder.counters().last_bad_channels, 5);
}

TEST(UsbProtocol, ResetForgetsTheSequenceSoANewConnectionCountsNoGap) {
  UsbFrameDecoder decoder(kChannels);
  (void)decode(decoder, packet(100));
  decoder.reset();
  expect_poses(decode(decoder, packet(1)), {1});
  EXPECT_EQ(decoder.counters().late, 0);
  EXPECT_EQ(decoder.counters().frames, 2);
}

TEST(UsbProtocol, RejectsChannelCountsOutOfRange) {
  EXPECT_THROW(UsbFrameDecoder(0), std::invalid_argument);
  EXPECT_THROW(UsbFrameDecoder(kUsbFrameMaxChannels + 1), std::invalid_argument);
  std::vector<std::uint8_t> out;
  EXPECT_THROW(encode_usb_frame(0, 0, std::vector<float>(kUsbFrameMaxChannels + 1), out),
               std::invalid_argument);
}

// The fuzzer's seeds (fuzz/corpus/usb, 5 channels like fuzz/usb_fuzz.cpp) as a regression test:
// none may crash the decoder, and those named valid* must decode at least one frame.
TEST(UsbProtocol, FuzzSeedsDecode) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(MOCAPSEG_SOURCE_DIR) / "fuzz" / "corpus" / "usb";
  int seeds = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    SCOPED_TRACE(entry.path().string());
    std::ifstream in(entry.path(), std::ios::binary);
    const std::vector<std::uint8_t> bytes{std::istreambuf_iterator<char>(in), {}};
    UsbFrameDecoder decoder(5);
    const Received received = decode(decoder, bytes, 64);
    if (entry.path().filename().string().starts_with("valid")) {
      EXPECT_FALSE(received.sequences.empty());
    }
    ++seeds;
  }
  EXPECT_GE(seeds, 3);
}

}  // namespace
}  // namespace mocapseg::drivers
