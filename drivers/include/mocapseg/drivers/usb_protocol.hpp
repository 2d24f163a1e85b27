// The frame format a USB capture device sends on its IN endpoint (docs/usb-protocol.md): one
// packet per frame, little-endian,
//   magic "MCSG" | version 1 | flags 0 | channels u16 | sequence u32 | device time u64 (us)
//   | channels x float32 (the AMC channel values of the user's skeleton, AMC order, degrees)
//   | CRC-32/ISO-HDLC of everything before it.
// Packets may arrive split over transfers or several to a transfer, so the decoder is a byte
// stream parser: it resynchronises on the magic after garbage, drops a packet whose CRC is wrong
// (never the stream) and counts sequence gaps as dropped frames.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace mocapseg::drivers {

inline constexpr std::uint8_t kUsbFrameMagic[4] = {'M', 'C', 'S', 'G'};
inline constexpr std::uint8_t kUsbFrameVersion = 1;
inline constexpr std::size_t kUsbFrameHeaderBytes = 20;  ///< magic .. device time
inline constexpr std::size_t kUsbFrameCrcBytes = 4;
/// Upper bound of the channel count field a decoder accepts (CMU skeletons have 62).
inline constexpr int kUsbFrameMaxChannels = 1024;

/// Bytes of one packet carrying `channels` values.
[[nodiscard]] constexpr std::size_t usb_frame_bytes(int channels) {
  return kUsbFrameHeaderBytes + 4 * static_cast<std::size_t>(channels) + kUsbFrameCrcBytes;
}

/// CRC-32/ISO-HDLC (zlib's): reflected polynomial 0xEDB88320, init and xorout 0xFFFFFFFF;
/// "123456789" gives 0xCBF43926.
[[nodiscard]] std::uint32_t crc32(std::span<const std::uint8_t> bytes) noexcept;

/// Appends one packet to `out`: what a device sends (tests, fuzz seeds and firmware authors use
/// it as the reference). Throws std::invalid_argument for more than kUsbFrameMaxChannels values.
void encode_usb_frame(std::uint32_t sequence, std::uint64_t device_time_us,
                      std::span<const float> channels, std::vector<std::uint8_t>& out);

/// What the decoder saw since construction or reset(); every packet it could frame is in exactly
/// one of frames, bad_crc, bad_header, bad_values, duplicates, late.
struct UsbDecoderCounters {
  std::int64_t frames = 0;         ///< good packets handed out
  std::int64_t dropped = 0;        ///< sequence numbers skipped: frames the device sent, we lost
  std::int64_t bad_crc = 0;        ///< packets dropped for a CRC mismatch
  std::int64_t bad_header = 0;     ///< magic found but version, flags or channel count wrong
  /// packets dropped for a channel value that is not finite (NaN, infinity): a valid CRC over
  /// a device's bad reading; the sequence gap counts the frame dropped
  std::int64_t bad_values = 0;
  std::int64_t duplicates = 0;     ///< a repeat of the last sequence number, discarded
  std::int64_t late = 0;           ///< older than the newest frame (reordered), discarded
  /// bytes skipped while looking for the magic, including the rest of a rejected packet
  std::int64_t garbage_bytes = 0;
  int last_bad_channels = -1;      ///< channel count of the latest wrong-count header, or -1
};

/// One decoded packet. `channels` points into the decoder and is valid until the next call.
struct UsbFrame {
  std::int64_t sequence = 0;  ///< the packet's sequence number, unwrapped past 2^32
  double device_time = 0;     ///< seconds of the device clock
  std::span<const double> channels;
};

/// Byte-stream parser for one skeleton's channel count. Allocates only in its constructor.
class UsbFrameDecoder {
 public:
  /// Throws std::invalid_argument unless 0 < channels <= kUsbFrameMaxChannels.
  explicit UsbFrameDecoder(int channels);

  /// Copies as many of `bytes` as fit into the decoder's buffer and returns how many; call next()
  /// until it returns false before pushing the rest. feed() does both.
  [[nodiscard]] std::size_t push(std::span<const std::uint8_t> bytes) noexcept;
  /// Decodes the next good packet from the buffered bytes into `frame`; false when the buffer
  /// holds no complete packet any more.
  [[nodiscard]] bool next(UsbFrame& frame) noexcept;

  /// Pushes all of `bytes`, calling `on_frame(const UsbFrame&)` for each good packet.
  template <typename OnFrame>
  void feed(std::span<const std::uint8_t> bytes, OnFrame&& on_frame) {
    UsbFrame frame;
    while (!bytes.empty()) {
      bytes = bytes.subspan(push(bytes));
      while (next(frame)) on_frame(frame);
    }
  }

  /// Forgets buffered bytes and the last sequence number (a new connection: the device may have
  /// restarted its count); counters keep counting.
  void reset() noexcept;

  [[nodiscard]] const UsbDecoderCounters& counters() const { return counters_; }
  [[nodiscard]] int channels() const { return channels_; }

 private:
  enum class Verdict { frame, reject, need_more };
  [[nodiscard]] Verdict examine(const std::uint8_t* packet, std::size_t available) noexcept;
  [[nodiscard]] bool accept_sequence(std::uint32_t sequence) noexcept;
  [[nodiscard]] bool find_magic() noexcept;

  int channels_;
  std::size_t packet_bytes_;
  std::vector<std::uint8_t> buffer_;  // two packets: one being framed, room for the next
  std::size_t begin_ = 0;             // first unparsed byte
  std::size_t end_ = 0;               // one past the last buffered byte
  std::vector<double> values_;        // the channels of the latest frame
  bool have_sequence_ = false;
  std::uint32_t last_sequence_ = 0;
  std::int64_t unwrapped_ = 0;
  UsbDecoderCounters counters_;
};

}  // namespace mocapseg::drivers
