#include "mocapseg/drivers/natnet_protocol.hpp"

#include <algorithm>
#include <functional>

#include "byte_order.hpp"

namespace mocapseg::drivers::natnet {

namespace {

constexpr std::size_t kPacketHeader = 4;
constexpr std::size_t kRigidBodyBytes = 38;      // id, xyz, xyzw, mean error, params
constexpr std::size_t kLabeledMarkerBytes = 26;  // id, xyz, size, params, residual (3.0+)
constexpr std::size_t kServerInfoBytes = kNameBytes + 4 + 4 + 8 + 2 + 1 + 4;

bool sized_sections(Version v) { return v.major > 4 || (v.major == 4 && v.minor >= 1); }
bool orientation_offsets(Version v) { return v.major > 4 || (v.major == 4 && v.minor >= 2); }
bool marker_names(Version v) { return v.major >= 4; }

/// The payload of a packet of message `id`, checked against the header's size.
Rejection payload_of(std::span<const std::uint8_t> packet, MessageId id,
                     std::span<const std::uint8_t>& payload) {
  if (const Rejection r = check_message(packet); r != Rejection::none) return r;
  if (message_id(packet) != id) return Rejection::wrong_message;
  payload = packet.subspan(kPacketHeader);
  return Rejection::none;
}

/// A section's item count (and, from 4.1, its byte size, which the items themselves tell too);
/// -1 when negative or more items than the bytes left could hold.
std::int32_t section(LittleEndianReader& in, Version v, std::size_t min_item_bytes) {
  const std::int32_t n = in.i32();
  if (sized_sections(v)) in.skip(4);
  if (n < 0 || static_cast<std::size_t>(n) > in.left() / std::max<std::size_t>(min_item_bytes, 1))
    return -1;
  return n;
}

RigidBodyPose read_rigid_body(LittleEndianReader& in) {
  RigidBodyPose body;
  body.id = in.i32();
  for (float& f : body.position) f = in.f32();
  for (float& f : body.orientation) f = in.f32();
  body.mean_error = in.f32();
  body.tracked = (in.i16() & 0x01) != 0;
  return body;
}

/// Skips the channels of a force plate or device: id, n channels, each n frames of f32.
bool skip_analog(LittleEndianReader& in) {
  in.skip(4);
  const std::int32_t channels = in.i32();
  if (channels < 0 || static_cast<std::size_t>(channels) > in.left() / 4) return false;
  for (std::int32_t c = 0; c < channels; ++c) {
    const std::int32_t frames = in.i32();
    if (frames < 0 || static_cast<std::size_t>(frames) > in.left() / 4) return false;
    in.skip(4 * static_cast<std::size_t>(frames));
  }
  return in.ok();
}

std::string read_fixed_name(LittleEndianReader& in) {
  std::string name;
  for (std::size_t i = 0; i < kNameBytes; ++i) {
    const char c = static_cast<char>(in.u8());
    if (c == '\0') {
      in.skip(kNameBytes - i - 1);
      break;
    }
    name += c;
  }
  return name;
}

Version read_version(LittleEndianReader& in) {
  Version v;
  v.major = in.u8();
  v.minor = in.u8();
  v.build = in.u8();
  v.revision = in.u8();
  return v;
}

bool read_bone_description(LittleEndianReader& in, Version v, BoneDescription& bone) {
  bone.name = std::string(in.c_string());
  bone.id = in.i32();
  bone.parent = in.i32();
  for (float& f : bone.offset) f = in.f32();
  if (orientation_offsets(v)) in.skip(16);
  const std::int32_t markers = in.i32();
  if (markers < 0 || static_cast<std::size_t>(markers) > in.left() / 16) return false;
  in.skip(16 * static_cast<std::size_t>(markers));  // positions and active labels
  if (marker_names(v))
    for (std::int32_t m = 0; m < markers; ++m) (void)in.c_string();
  return in.ok();
}

/// One model description of `type`; false when it is malformed.
bool read_description(LittleEndianReader& in, Version v, std::int32_t type, ModelDefinitions& out) {
  if (type == 0) {
    out.marker_sets.emplace_back(in.c_string());
    const std::int32_t markers = in.i32();
    if (markers < 0 || static_cast<std::size_t>(markers) > in.left()) return false;
    for (std::int32_t m = 0; m < markers; ++m) (void)in.c_string();
  } else if (type == 1) {
    if (!read_bone_description(in, v, out.rigid_bodies.emplace_back())) return false;
  } else {
    SkeletonDescription& skeleton = out.skeletons.emplace_back();
    skeleton.name = std::string(in.c_string());
    skeleton.id = in.i32();
    const std::int32_t bones = in.i32();
    if (bones < 0 || static_cast<std::size_t>(bones) > in.left() / 21) return false;
    for (std::int32_t b = 0; b < bones; ++b)
      if (!read_bone_description(in, v, skeleton.bones.emplace_back())) return false;
  }
  return in.ok();
}

// --- encoders ---

void begin_packet(LittleEndianWriter& out, MessageId id) {
  out.u16(id);
  out.u16(0);  // patched by end_packet
}

std::vector<std::uint8_t> end_packet(LittleEndianWriter&& out) {
  out.patch_u16(2, static_cast<std::uint16_t>(out.size() - kPacketHeader));
  return std::move(out).bytes();
}

void write_fixed_name(LittleEndianWriter& out, std::string_view name) {
  const std::size_t n = std::min(name.size(), kNameBytes - 1);
  for (std::size_t i = 0; i < n; ++i) out.u8(static_cast<std::uint8_t>(name[i]));
  out.zeros(kNameBytes - n);
}

void write_version(LittleEndianWriter& out, Version v) {
  for (const std::uint8_t b : {v.major, v.minor, v.build, v.revision}) out.u8(b);
}

/// count, [size], items: `items` writes the section's contents.
void write_section(LittleEndianWriter& out, Version v, std::size_t count,
                   const std::function<void(LittleEndianWriter&)>& items) {
  LittleEndianWriter body;
  items(body);
  out.i32(static_cast<std::int32_t>(count));
  if (sized_sections(v)) out.i32(static_cast<std::int32_t>(body.size()));
  out.append(body.view());
}

void write_rigid_body(LittleEndianWriter& out, const RigidBodyPose& body) {
  out.i32(body.id);
  for (const float f : body.position) out.f32(f);
  for (const float f : body.orientation) out.f32(f);
  out.f32(body.mean_error);
  out.i16(body.tracked ? 1 : 0);
}

void write_bone_description(LittleEndianWriter& out, Version v, const BoneDescription& bone) {
  out.text(bone.name);
  out.i32(bone.id);
  out.i32(bone.parent);
  for (const float f : bone.offset) out.f32(f);
  if (orientation_offsets(v)) {
    for (const float f : {0.0f, 0.0f, 0.0f, 1.0f}) out.f32(f);
  }
  out.i32(0);  // no markers
}

/// type, [size], description.
void write_description(LittleEndianWriter& out, Version v, std::int32_t type,
                       const std::function<void(LittleEndianWriter&)>& description) {
  LittleEndianWriter body;
  description(body);
  out.i32(type);
  if (sized_sections(v)) out.i32(static_cast<std::int32_t>(body.size()));
  out.append(body.view());
}

}  // namespace

std::string_view to_string(Rejection rejection) {
  switch (rejection) {
    case Rejection::none:
      return "ok";
    case Rejection::too_short:
      return "shorter than the 4-byte NatNet header";
    case Rejection::wrong_message:
      return "another message than expected";
    case Rejection::size_mismatch:
      return "header's payload size differs from the datagram's";
    case Rejection::truncated:
      return "a field or count runs past the end";
    case Rejection::unsupported_version:
      return "NatNet before 3.0 is not supported";
    case Rejection::trailing_bytes:
      return "bytes after the end-of-data tag";
    case Rejection::unknown_message:
      return "a message id NatNet does not define";
  }
  return "?";
}

int message_id(std::span<const std::uint8_t> packet) noexcept {
  if (packet.size() < kPacketHeader) return -1;
  return packet[0] | packet[1] << 8;
}

Rejection check_message(std::span<const std::uint8_t> packet) noexcept {
  if (packet.size() < kPacketHeader) return Rejection::too_short;
  const int id = message_id(packet);
  if (id > kDiscovery && id != kUnrecognizedRequest) return Rejection::unknown_message;
  if (static_cast<std::size_t>(packet[2] | packet[3] << 8) != packet.size() - kPacketHeader)
    return Rejection::size_mismatch;
  return Rejection::none;
}

Rejection decode_server_info(std::span<const std::uint8_t> packet, ServerInfo& out) {
  std::span<const std::uint8_t> payload;
  if (const Rejection r = payload_of(packet, kServerInfo, payload); r != Rejection::none) return r;
  if (payload.size() < kServerInfoBytes) return Rejection::truncated;
  LittleEndianReader in(payload);
  out.application = read_fixed_name(in);
  out.application_version = read_version(in);
  out.natnet = read_version(in);
  out.clock_frequency = in.u64();
  out.data_port = in.u16();
  out.multicast = in.u8() != 0;
  for (std::uint8_t& b : out.multicast_group) b = in.u8();
  return in.ok() ? Rejection::none : Rejection::truncated;
}

Rejection decode_frame(std::span<const std::uint8_t> packet, Version v, FrameOfData& out) noexcept {
  std::span<const std::uint8_t> payload;
  if (const Rejection r = payload_of(packet, kFrameOfData, payload); r != Rejection::none) return r;
  if (v.major < 3) return Rejection::unsupported_version;
  out.rigid_bodies.clear();
  out.skeletons.clear();
  out.bones.clear();
  LittleEndianReader in(payload);
  out.frame = in.i32();
  const std::int32_t marker_sets = section(in, v, 5);
  if (marker_sets < 0) return Rejection::truncated;
  for (std::int32_t s = 0; s < marker_sets; ++s) {
    (void)in.c_string();
    const std::int32_t markers = in.i32();
    if (markers < 0 || static_cast<std::size_t>(markers) > in.left() / 12)
      return Rejection::truncated;
    in.skip(12 * static_cast<std::size_t>(markers));
  }
  const std::int32_t legacy = section(in, v, 12);
  if (legacy < 0) return Rejection::truncated;
  in.skip(12 * static_cast<std::size_t>(legacy));
  const std::int32_t bodies = section(in, v, kRigidBodyBytes);
  if (bodies < 0) return Rejection::truncated;
  for (std::int32_t b = 0; b < bodies; ++b) out.rigid_bodies.push_back(read_rigid_body(in));
  const std::int32_t skeletons = section(in, v, 8);
  if (skeletons < 0) return Rejection::truncated;
  for (std::int32_t s = 0; s < skeletons; ++s) {
    SkeletonPose& skeleton = out.skeletons.emplace_back();
    skeleton.id = in.i32();
    const std::int32_t bones = in.i32();
    if (bones < 0 || static_cast<std::size_t>(bones) > in.left() / kRigidBodyBytes)
      return Rejection::truncated;
    skeleton.first_bone = out.bones.size();
    skeleton.bones = static_cast<std::size_t>(bones);
    for (std::int32_t b = 0; b < bones; ++b) out.bones.push_back(read_rigid_body(in));
  }
  if (sized_sections(v)) {  // assets: not used here, skipped by their byte size
    in.skip(4);
    const std::int32_t bytes = in.i32();
    if (bytes < 0) return Rejection::truncated;
    in.skip(static_cast<std::size_t>(bytes));
  }
  out.labeled_markers = section(in, v, kLabeledMarkerBytes);
  if (out.labeled_markers < 0) return Rejection::truncated;
  in.skip(kLabeledMarkerBytes * static_cast<std::size_t>(out.labeled_markers));
  for (int analog = 0; analog < 2; ++analog) {  // force plates, then devices
    const std::int32_t n = section(in, v, 8);
    if (n < 0) return Rejection::truncated;
    for (std::int32_t i = 0; i < n; ++i)
      if (!skip_analog(in)) return Rejection::truncated;
  }
  in.skip(8);  // SMPTE timecode and subframe
  out.timestamp = in.f64();
  out.mid_exposure = in.u64();
  out.data_received = in.u64();
  out.transmitted = in.u64();
  const std::int16_t params = in.i16();
  out.recording = (params & 0x01) != 0;
  out.models_changed = (params & 0x02) != 0;
  (void)in.i32();  // end of data
  if (!in.ok()) return Rejection::truncated;
  return in.left() == 0 ? Rejection::none : Rejection::trailing_bytes;
}

Rejection decode_model_definitions(std::span<const std::uint8_t> packet, Version v,
                                   ModelDefinitions& out) {
  std::span<const std::uint8_t> payload;
  if (const Rejection r = payload_of(packet, kModelDef, payload); r != Rejection::none) return r;
  if (v.major < 3) return Rejection::unsupported_version;
  out = {};
  LittleEndianReader in(payload);
  const std::int32_t n = in.i32();
  if (n < 0 || static_cast<std::size_t>(n) > in.left() / 4) return Rejection::truncated;
  for (std::int32_t d = 0; d < n; ++d) {
    const std::int32_t type = in.i32();
    if (!sized_sections(v)) {
      if (type < 0 || type > 2) break;  // cannot be skipped without a size
      if (!read_description(in, v, type, out)) return Rejection::truncated;
      continue;
    }
    const std::int32_t size = in.i32();
    if (size < 0 || static_cast<std::size_t>(size) > in.left()) return Rejection::truncated;
    const std::size_t end = in.offset() + static_cast<std::size_t>(size);
    if (type >= 0 && type <= 2 && !read_description(in, v, type, out)) return Rejection::truncated;
    if (in.offset() > end) return Rejection::truncated;
    in.skip(end - in.offset());
  }
  return in.ok() ? Rejection::none : Rejection::truncated;
}

std::vector<std::uint8_t> encode_request(MessageId id) {
  LittleEndianWriter out;
  begin_packet(out, id);
  return end_packet(std::move(out));
}

std::vector<std::uint8_t> encode_connect(std::string_view client, Version version) {
  LittleEndianWriter out;
  begin_packet(out, kConnect);
  write_fixed_name(out, client);
  write_version(out, version);
  write_version(out, version);
  return end_packet(std::move(out));
}

std::vector<std::uint8_t> encode_server_info(const ServerInfo& info) {
  LittleEndianWriter out;
  begin_packet(out, kServerInfo);
  write_fixed_name(out, info.application);
  write_version(out, info.application_version);
  write_version(out, info.natnet);
  out.u64(info.clock_frequency);
  out.u16(info.data_port);
  out.u8(info.multicast ? 1 : 0);
  for (const std::uint8_t b : info.multicast_group) out.u8(b);
  return end_packet(std::move(out));
}

std::vector<std::uint8_t> encode_frame(const FrameOfData& frame, Version v) {
  LittleEndianWriter out;
  begin_packet(out, kFrameOfData);
  out.i32(frame.frame);
  const auto nothing = [](LittleEndianWriter&) {};
  write_section(out, v, 0, nothing);  // marker sets
  write_section(out, v, 0, nothing);  // legacy markers
  write_section(out, v, frame.rigid_bodies.size(), [&](LittleEndianWriter& body) {
    for (const RigidBodyPose& b : frame.rigid_bodies) write_rigid_body(body, b);
  });
  write_section(out, v, frame.skeletons.size(), [&](LittleEndianWriter& body) {
    for (const SkeletonPose& s : frame.skeletons) {
      body.i32(s.id);
      body.i32(static_cast<std::int32_t>(s.bones));
      for (std::size_t b = 0; b < s.bones; ++b)
        write_rigid_body(body, frame.bones[s.first_bone + b]);
    }
  });
  if (sized_sections(v)) write_section(out, v, 0, nothing);  // assets
  write_section(out, v, 0, nothing);                         // labeled markers
  write_section(out, v, 0, nothing);                         // force plates
  write_section(out, v, 0, nothing);                         // devices
  out.u32(0);
  out.u32(0);
  out.f64(frame.timestamp);
  out.u64(frame.mid_exposure);
  out.u64(frame.data_received);
  out.u64(frame.transmitted);
  out.i16(static_cast<std::int16_t>((frame.recording ? 1 : 0) | (frame.models_changed ? 2 : 0)));
  out.i32(0);
  return end_packet(std::move(out));
}

std::vector<std::uint8_t> encode_model_definitions(const ModelDefinitions& models, Version v) {
  LittleEndianWriter out;
  begin_packet(out, kModelDef);
  out.i32(static_cast<std::int32_t>(models.marker_sets.size() + models.rigid_bodies.size() +
                                    models.skeletons.size()));
  for (const std::string& name : models.marker_sets)
    write_description(out, v, 0, [&](LittleEndianWriter& d) {
      d.text(name);
      d.i32(0);
    });
  for (const BoneDescription& body : models.rigid_bodies)
    write_description(out, v, 1,
                      [&](LittleEndianWriter& d) { write_bone_description(d, v, body); });
  for (const SkeletonDescription& skeleton : models.skeletons)
    write_description(out, v, 2, [&](LittleEndianWriter& d) {
      d.text(skeleton.name);
      d.i32(skeleton.id);
      d.i32(static_cast<std::int32_t>(skeleton.bones.size()));
      for (const BoneDescription& bone : skeleton.bones) write_bone_description(d, v, bone);
    });
  return end_packet(std::move(out));
}

}  // namespace mocapseg::drivers::natnet
