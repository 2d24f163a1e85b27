// What the MVN and NatNet receivers share: one io_context with its named thread, the FrameSource
// life cycle (start, stop by posting to the thread, join), and the handover of a
// pose: segments -> skeleton bones (SegmentMap) -> AMC channels (PoseMapper) -> callback. A
// protocol derives, opens its sockets and decodes datagrams; it calls begin_pose / set_segment /
// hand_over per frame.
#pragma once

#include <atomic>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/udp.hpp>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "mocapseg/drivers/network_receiver.hpp"
#include "mocapseg/drivers/pose_mapping.hpp"
#include "mocapseg/drivers/segment_map.hpp"
#include "mocapseg/source_thread.hpp"

namespace mocapseg::drivers::detail {

namespace asio = boost::asio;
using udp = asio::ip::udp;
using error_code = boost::system::error_code;

/// Largest UDP payload: a datagram never needs more.
inline constexpr std::size_t kMaxDatagram = 65536;

/// Asks for a 4 MiB socket receive buffer (Linux caps it at net.core.rmem_max): datagrams that
/// arrive while the io thread is descheduled then wait in the kernel instead of being lost. A
/// refusal is not an error; the default buffer still works.
inline void enlarge_receive_buffer(udp::socket& socket) noexcept {
  error_code ignored;
  socket.set_option(asio::socket_base::receive_buffer_size(4 << 20), ignored);
}

class ReceiverImpl {
 public:
  ReceiverImpl(Skeleton skeleton, std::string thread_name, std::string peer);
  virtual ~ReceiverImpl();  ///< derived classes stop() first: their sockets die before this

  void start(FrameSource::Callback callback);
  void stop();
  void wait();
  [[nodiscard]] SourceStatus status() const;
  [[nodiscard]] PacketCounts counts() const;
  [[nodiscard]] const Skeleton& skeleton() const { return skeleton_; }
  [[nodiscard]] virtual std::uint16_t local_port() const = 0;
  /// NetworkReceiver::peer().
  [[nodiscard]] std::string peer() const;
  /// Once the io thread has ended: why no frame came, in the protocol's terms (without the peer).
  [[nodiscard]] virtual std::string why_no_frames() const = 0;

 protected:
  /// io thread, once: start the first reads (and a handshake). May throw.
  virtual void begin() = 0;

  /// The mapping to use from now on (NatNet learns bone names after the handshake).
  void set_map(SegmentMap map);
  void begin_pose() noexcept;
  /// One streamed segment, in the source's axes; ignored when the map has no bone for it.
  void set_segment(int id, const float* position, const float* wxyz) noexcept;
  /// After the pose's segments: the first segment the map drives that the pose did not set, as
  /// "no segment 3 (lowerback)"; empty when it set them all.
  [[nodiscard]] std::string missing_segment() const;
  /// The sender of the frame about to be handed over, for peer(); io thread.
  void note_frame_sender(const udp::endpoint& sender);
  /// Maps the pose onto the channels and calls back.
  void hand_over() noexcept;
  /// A non-fatal problem, e.g. a rejected datagram: kept as last_error with the peer's name.
  void report(const std::string& problem);
  void set_connected(bool connected) noexcept { connected_.store(connected); }
  /// Ends the source by itself (no error): the io loop stops, wait() returns.
  void finish() noexcept;

  asio::io_context io_;
  std::atomic<std::int64_t> packets_{0}, rejected_{0}, lost_{0}, late_{0}, duplicates_{0},
      other_characters_{0}, incomplete_{0};
  std::string peer_;  ///< "MVN 127.0.0.1:9763", for messages; set before start()

 private:
  void run() noexcept;

  Skeleton skeleton_;
  std::string thread_name_;
  PoseMapper mapper_;
  SegmentMap map_;
  std::vector<int> mapped_segments_;    // the ids map_ drives a bone with, ascending
  std::vector<SegmentPose> poses_;      // per bone, in skeleton axes
  std::vector<std::uint8_t> streamed_;  // per bone: set this frame
  std::vector<double> channels_;
  FrameSource::Callback callback_;

  SourceThread thread_;  // the io thread: a frame callback may stop its own receiver
  bool started_ = false;  // start() runs once (the caller's thread)
  std::atomic<bool> connected_{false};
  std::atomic<std::int64_t> frames_{0};
  udp::endpoint frame_sender_;  // io thread: whose frame was handed over last
  mutable std::mutex mutex_;    // guards last_error_ and frame_sender_name_
  std::string last_error_;
  std::string frame_sender_name_;  // frame_sender_ as "HOST:PORT", once a frame came
};

}  // namespace mocapseg::drivers::detail
