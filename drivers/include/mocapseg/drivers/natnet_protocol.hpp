// OptiTrack NatNet over UDP, as NaturalPoint's NatNet SDK sample PacketClient.cpp decodes it
// (SDK 3.1 and 4.1; Apache-2.0). Little-endian. Every packet: message id u16, payload bytes u16,
// payload. The client sends NAT_CONNECT to the server's command port (1510); the server answers
// NAT_SERVERINFO, whose NatNet version decides the layout of everything after it:
//
//   frame of mocap data (NAT_FRAMEOFDATA, 3.x and 4.0):
//     frame i32 | marker sets: n, {name\0, n, xyz f32...} | legacy markers: n, xyz... |
//     rigid bodies: n, {id i32, xyz, qx qy qz qw f32, mean error f32, params i16 (bit 0: tracked)}
//     | skeletons: n, {id i32, n, rigid body...} | labeled markers: n, {id i32, xyz, size f32,
//     params i16, residual f32} | force plates: n, {id, channels n, {frames n, f32...}} |
//     devices: as force plates | timecode u32, subframe u32 | timestamp f64 |
//     camera mid-exposure, data received, transmit u64 | params i16 (bit 0: recording, bit 1:
//     tracked models changed) | end of data i32 (0)
//   4.1 and later: every section's count is followed by its size in bytes (i32), and an asset
//     section (count, size, contents skipped) follows the skeletons.
//
//   model definitions (NAT_MODELDEF): n, {type i32, [4.1+: size i32], description}: 0 marker
//   set {name\0, n, name\0...}, 1 rigid body {name\0, id, parent id, offset xyz, [4.2+: offset
//   orientation xyzw], n markers, xyz..., active labels i32..., [4.0+: name\0...]}, 2 skeleton
//   {name\0, id, n, rigid body...}. Other types end the parse before 4.1 (they carry no size).
//
// Decoders are pure functions on bytes; the encoders produce what Motive sends, for test servers.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace mocapseg::drivers::natnet {

enum MessageId : std::uint16_t {
  kConnect = 0,
  kServerInfo = 1,
  kRequestModelDef = 4,
  kModelDef = 5,
  kFrameOfData = 7,
  kKeepAlive = 10,
  kDiscovery = 14,  ///< the highest of the ids 0..14 NatNet defines in sequence
  kUnrecognizedRequest = 100,
};

inline constexpr std::uint16_t kDefaultCommandPort = 1510;
inline constexpr std::size_t kNameBytes = 256;  ///< MAX_NAMELENGTH of the fixed-size names

struct Version {
  std::uint8_t major = 0, minor = 0, build = 0, revision = 0;
  friend bool operator==(const Version&, const Version&) = default;
};

struct ServerInfo {
  std::string application;  ///< e.g. "Motive"
  Version application_version;
  Version natnet;
  std::uint64_t clock_frequency = 0;  ///< ticks per second of the high-resolution timestamps
  std::uint16_t data_port = 1511;
  bool multicast = true;
  std::array<std::uint8_t, 4> multicast_group{239, 255, 42, 99};
};

struct RigidBodyPose {
  std::int32_t id = 0;  ///< in a skeleton: skeleton id << 16 | bone id
  std::array<float, 3> position{};
  std::array<float, 4> orientation{0, 0, 0, 1};  ///< qx qy qz qw, as on the wire
  float mean_error = 0;
  bool tracked = false;
};

struct SkeletonPose {
  std::int32_t id = 0;
  std::size_t first_bone = 0;  ///< into FrameOfData::bones
  std::size_t bones = 0;
};

/// One frame; vectors keep their capacity between frames, so decoding into the same object
/// allocates only while they grow.
struct FrameOfData {
  std::int32_t frame = 0;
  std::vector<RigidBodyPose> rigid_bodies;
  std::vector<SkeletonPose> skeletons;
  std::vector<RigidBodyPose> bones;  ///< every skeleton's bones, back to back
  std::int32_t labeled_markers = 0;
  double timestamp = 0;  ///< seconds since the server started
  std::uint64_t mid_exposure = 0, data_received = 0, transmitted = 0;
  bool recording = false;
  bool models_changed = false;
};

struct BoneDescription {
  std::string name;
  std::int32_t id = 0;
  std::int32_t parent = -1;
  std::array<float, 3> offset{};
};

struct SkeletonDescription {
  std::string name;
  std::int32_t id = 0;
  std::vector<BoneDescription> bones;
};

struct ModelDefinitions {
  std::vector<BoneDescription> rigid_bodies;
  std::vector<SkeletonDescription> skeletons;
  std::vector<std::string> marker_sets;
};

enum class Rejection {
  none,
  too_short,            ///< fewer than the 4 header bytes
  wrong_message,        ///< not the message this decoder reads
  size_mismatch,        ///< the header's payload size is not the datagram's
  truncated,            ///< a field or count runs past the end
  unsupported_version,  ///< NatNet before 3.0
  trailing_bytes,       ///< bytes left after the end-of-data tag
  unknown_message,      ///< a message id NatNet does not define
};
[[nodiscard]] std::string_view to_string(Rejection rejection);

/// The message id of a packet, or -1 when it has fewer than 4 bytes.
[[nodiscard]] int message_id(std::span<const std::uint8_t> packet) noexcept;
/// Whether a packet is a NatNet message at all: a 4-byte header with a message id NatNet defines
/// and the size of the rest of the packet as its payload size.
[[nodiscard]] Rejection check_message(std::span<const std::uint8_t> packet) noexcept;

[[nodiscard]] Rejection decode_server_info(std::span<const std::uint8_t> packet, ServerInfo& out);
[[nodiscard]] Rejection decode_frame(std::span<const std::uint8_t> packet, Version version,
                                     FrameOfData& out) noexcept;
/// Stops at a description type it cannot skip (before 4.1); what came before it is kept.
[[nodiscard]] Rejection decode_model_definitions(std::span<const std::uint8_t> packet,
                                                 Version version, ModelDefinitions& out);

/// A message with an empty payload (NAT_REQUEST_MODELDEF, NAT_KEEPALIVE).
[[nodiscard]] std::vector<std::uint8_t> encode_request(MessageId id);
/// NAT_CONNECT as NatNetLib sends it: the client's name and versions in a 264-byte sender block.
[[nodiscard]] std::vector<std::uint8_t> encode_connect(std::string_view client, Version version);
[[nodiscard]] std::vector<std::uint8_t> encode_server_info(const ServerInfo& info);
[[nodiscard]] std::vector<std::uint8_t> encode_frame(const FrameOfData& frame, Version version);
[[nodiscard]] std::vector<std::uint8_t> encode_model_definitions(const ModelDefinitions& models,
                                                                 Version version);

}  // namespace mocapseg::drivers::natnet
