// Live frames from capture software on the network: Xsens MVN (UDP, MXTP02 quaternion poses) and
// OptiTrack NatNet (UDP, command-port handshake then frames of mocap data). Each receiver owns one
// io_context run by one named thread ("mocapseg-mvn", "mocapseg-natnet"); datagrams are decoded
// by the pure decoders (mvn_protocol.hpp, natnet_protocol.hpp), mapped onto the skeleton
// (segment_map.hpp, pose_mapping.hpp) and handed to the callback on that thread, stamped on the
// steady clock (the runtime's timebase). Bad, lost, late and duplicate packets are counted and
// reported in status(), never fatal; an exception anywhere in the thread ends the source and is
// reported in status().last_error, naming the peer.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "mocapseg/acclaim.hpp"
#include "mocapseg/frame_source.hpp"

namespace mocapseg::drivers {

namespace detail {
class ReceiverImpl;  // the io thread and its sockets, in receiver_core.hpp
}

struct ReceiverOptions {
  /// MVN: the local address and port to listen on (MVN sends to it). NatNet: the server's
  /// address and command port.
  std::string host = "127.0.0.1";
  std::uint16_t port = 0;
};

/// What a receiver has seen besides frames (status().dropped is `lost`).
struct PacketCounts {
  std::int64_t packets = 0;     ///< datagrams received
  std::int64_t rejected = 0;    ///< datagrams that did not decode (the reason is in last_error)
  std::int64_t lost = 0;        ///< samples/frames never received (sequence gaps)
  std::int64_t late = 0;        ///< datagrams of samples already passed (reordered)
  std::int64_t duplicates = 0;  ///< datagrams received twice
  std::int64_t other_characters = 0;  ///< MVN: datagrams of characters other than 0 (not followed)
  std::int64_t incomplete = 0;        ///< MVN: samples abandoned before all their datagrams came
};

/// How MVN segment ids map onto the skeleton (segment_map.hpp).
enum class MvnMapping {
  mvn,       ///< MVN's 23 body segments (a real MVN system)
  skeleton,  ///< segment id k + 1 is the ASF's bone k (a sender streaming the ASF itself)
};

class NetworkReceiver final : public FrameSource {
 public:
  explicit NetworkReceiver(std::unique_ptr<detail::ReceiverImpl> impl);
  ~NetworkReceiver() override;  ///< stop()
  NetworkReceiver(const NetworkReceiver&) = delete;
  NetworkReceiver& operator=(const NetworkReceiver&) = delete;

  /// Starts the receiver's thread. A receiver starts once: a second start() throws
  /// std::logic_error.
  void start(Callback callback) override;
  void stop() override;
  void wait() override;
  [[nodiscard]] SourceStatus status() const override;
  [[nodiscard]] const Skeleton& skeleton() const override;

  [[nodiscard]] PacketCounts counts() const;
  /// counts() as one line: "N packets; L lost, T late, D duplicate, R rejected", then the
  /// datagrams of other characters and the incomplete samples when there were any.
  [[nodiscard]] std::string diagnostics() const override;
  /// Whom the frames come from, for messages: "MVN 127.0.0.1:9763" (the address listened on, with
  /// the port bound) and once a frame came its sender ("MVN 127.0.0.1:9763 (frames from
  /// 10.0.0.5:50123)"), or "NatNet server 10.0.0.5:1510".
  [[nodiscard]] std::string peer() const;
  /// Once stopped, for a run that ended without a frame: peer() and why, e.g. "MVN
  /// 127.0.0.1:9763: no datagram arrived", "NatNet server 10.0.0.5:1510: never answered (4
  /// NAT_CONNECT sent)".
  [[nodiscard]] std::string why_no_frames() const;
  /// The local UDP port frames arrive on (MVN: the one bound, useful with port 0).
  [[nodiscard]] std::uint16_t local_port() const;

 private:
  std::unique_ptr<detail::ReceiverImpl> impl_;
};

/// Binds options.host:options.port now (throws std::runtime_error naming the address if it
/// cannot) and receives MVN datagrams once started.
[[nodiscard]] std::unique_ptr<NetworkReceiver> make_mvn_receiver(Skeleton skeleton,
                                                                 MvnMapping mapping,
                                                                 const ReceiverOptions& options);

/// Talks to the NatNet server at options.host:options.port (Motive's command port, 1510 by
/// default) once started: NAT_CONNECT until NAT_SERVERINFO answers (its NatNet version picks the
/// frame layout), NAT_REQUEST_MODELDEF for the skeleton's bone names, then frames: unicast on the
/// command socket (kept alive), or multicast on the announced group and data port. The first
/// skeleton in each frame drives the skeleton (SegmentMap::by_name).
[[nodiscard]] std::unique_ptr<NetworkReceiver> make_natnet_receiver(Skeleton skeleton,
                                                                    const ReceiverOptions& options);

}  // namespace mocapseg::drivers
