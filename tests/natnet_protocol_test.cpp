// Tests of the NatNet decoders: on real NatNet 3.0 packets captured from Motive 2.1 (the values
// checked against OptiTrack's SampleClient, see the data README), on frames and model definitions
// encoded in the 3.x and 4.1 layouts (every decoded pose equals what was encoded), and on
// truncated and corrupted copies (a clear rejection, never a crash).
#include "mocapseg/drivers/natnet_protocol.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "data_paths.hpp"

namespace mocapseg::drivers::natnet {
namespace {

constexpr Version kV3{3, 0, 0, 0};
constexpr Version kV31{3, 1, 0, 0};
constexpr Version kV41{4, 1, 0, 0};

std::vector<std::uint8_t> packet_file(const std::string& name) {
  std::ifstream in(testing::data_path("natnet/" + name), std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

#define REQUIRE_NATNET_DATA()                                                            \
  do {                                                                                   \
    if (!std::filesystem::exists(testing::data_path("natnet/mocapframe_packet_v3.bin"))) \
      GTEST_SKIP() << "NatNet packets not found under " MOCAPSEG_DATA_DIR "/natnet";     \
  } while (false)

TEST(NatNetRealPackets, ServerInfoFromMotive) {
  REQUIRE_NATNET_DATA();
  ServerInfo info;
  ASSERT_EQ(decode_server_info(packet_file("serverinfo_packet_v3.bin"), info), Rejection::none);
  EXPECT_EQ(info.application, "Motive");
  EXPECT_EQ(info.application_version, (Version{2, 1, 0, 0}));
  EXPECT_EQ(info.natnet, kV3);
  EXPECT_EQ(info.clock_frequency, 3312787u);
  EXPECT_EQ(info.data_port, 1511);
  EXPECT_TRUE(info.multicast);
  EXPECT_EQ(info.multicast_group, (std::array<std::uint8_t, 4>{239, 255, 42, 99}));
}

TEST(NatNetRealPackets, FrameOfMocapDataFromMotive) {
  REQUIRE_NATNET_DATA();
  FrameOfData frame;
  ASSERT_EQ(decode_frame(packet_file("mocapframe_packet_v3.bin"), kV3, frame), Rejection::none);
  EXPECT_EQ(frame.frame, 162734);
  ASSERT_EQ(frame.rigid_bodies.size(), 1u);
  const RigidBodyPose& body = frame.rigid_bodies[0];
  EXPECT_EQ(body.id, 2);
  EXPECT_FLOAT_EQ(body.position[0], 0.1744466f);
  EXPECT_FLOAT_EQ(body.position[1], 1.4471314f);
  EXPECT_FLOAT_EQ(body.position[2], -0.7343040f);
  EXPECT_FLOAT_EQ(body.orientation[0], -0.05459423f);
  EXPECT_FLOAT_EQ(body.orientation[1], 0.5099482f);
  EXPECT_FLOAT_EQ(body.orientation[2], 0.04370357f);
  EXPECT_FLOAT_EQ(body.orientation[3], -0.8573577f);
  EXPECT_FLOAT_EQ(body.mean_error, 0.0005152203f);
  EXPECT_TRUE(body.tracked);
  EXPECT_TRUE(frame.skeletons.empty());
  EXPECT_EQ(frame.labeled_markers, 6);
  EXPECT_NEAR(frame.timestamp, 1356.117, 1e-3);
  EXPECT_EQ(frame.mid_exposure, 1416497730518u);
  EXPECT_EQ(frame.data_received, 1416497745808u);
  EXPECT_EQ(frame.transmitted, 1416497748722u);
  EXPECT_FALSE(frame.recording);
}

TEST(NatNetRealPackets, OccludedFrameAndModelDefinitionsFromMotive) {
  REQUIRE_NATNET_DATA();
  FrameOfData frame;
  ASSERT_EQ(decode_frame(packet_file("mocapframe_packet_occluded_v3.bin"), kV3, frame),
            Rejection::none);
  EXPECT_EQ(frame.rigid_bodies.size(), 1u);
  ModelDefinitions models;
  ASSERT_EQ(decode_model_definitions(packet_file("modeldef_packet_v3.bin"), kV3, models),
            Rejection::none);
  ASSERT_EQ(models.rigid_bodies.size(), 1u);
  EXPECT_EQ(models.rigid_bodies[0].name, "RaceQuad");
  EXPECT_EQ(models.rigid_bodies[0].id, 2);
  EXPECT_EQ(models.rigid_bodies[0].parent, -1);
  EXPECT_EQ(models.marker_sets, (std::vector<std::string>{"RaceQuad", "all"}));
}

TEST(NatNetRealPackets, ConnectIsWhatNatNetLibSends) {
  REQUIRE_NATNET_DATA();
  EXPECT_EQ(encode_connect("NatNetLib", kV3), packet_file("connect_packet_v3.bin"));
  EXPECT_EQ(encode_request(kRequestModelDef), packet_file("requestmodeldef_packet_v3.bin"));
}

TEST(NatNetRealPackets, EveryTruncationIsRejectedAndFlippedBytesNeverCrash) {
  REQUIRE_NATNET_DATA();
  const auto good = packet_file("mocapframe_packet_v3.bin");
  FrameOfData frame;
  for (std::size_t n = 0; n < good.size(); ++n) {
    std::vector<std::uint8_t> cut(good.begin(), good.begin() + static_cast<long>(n));
    EXPECT_NE(decode_frame(cut, kV3, frame), Rejection::none) << "cut to " << n;
    if (cut.size() >= 4) {  // the header patched to the cut length: the body runs out instead
      cut[2] = static_cast<std::uint8_t>((n - 4) & 0xff);
      cut[3] = static_cast<std::uint8_t>((n - 4) >> 8);
      EXPECT_NE(decode_frame(cut, kV3, frame), Rejection::none) << "cut to " << n;
    }
  }
  for (std::size_t at = 4; at < good.size(); ++at) {
    auto flipped = good;
    flipped[at] ^= 0xff;
    (void)decode_frame(flipped, kV3, frame);  // any answer but a crash (ASan, UBSan in fuzz)
  }
  EXPECT_EQ(decode_frame(good, Version{2, 9, 0, 0}, frame), Rejection::unsupported_version);
  ServerInfo info;
  EXPECT_EQ(decode_server_info(good, info), Rejection::wrong_message);
}

// Random bytes sent back to NAT_CONNECT were passed over as another client's traffic. A packet
// is a NatNet message only with a message id NatNet defines and its own size in its header.
TEST(NatNetMessages, APacketIsAMessageOnlyWithADefinedIdAndItsOwnSize) {
  EXPECT_EQ(check_message(encode_request(kKeepAlive)), Rejection::none);
  EXPECT_EQ(check_message(encode_server_info({})), Rejection::none);
  EXPECT_EQ(check_message(std::vector<std::uint8_t>{kUnrecognizedRequest, 0, 0, 0}),
            Rejection::none);
  EXPECT_EQ(check_message(std::vector<std::uint8_t>{0x01, 0x00, 0x00}), Rejection::too_short);
  EXPECT_EQ(check_message(std::vector<std::uint8_t>{0x0f, 0x00, 0x00, 0x00}),
            Rejection::unknown_message);  // 15: past NAT_DISCOVERY
  EXPECT_EQ(check_message(std::vector<std::uint8_t>{0x34, 0x12, 0x01, 0x00, 0xab}),
            Rejection::unknown_message);
  auto wrong_size = encode_request(kRequestModelDef);
  wrong_size.push_back(0);
  EXPECT_EQ(check_message(wrong_size), Rejection::size_mismatch);
  FrameOfData frame;
  EXPECT_EQ(decode_frame(std::vector<std::uint8_t>{0x34, 0x12, 0x00, 0x00}, kV41, frame),
            Rejection::unknown_message);
}

FrameOfData skeleton_frame() {
  FrameOfData frame;
  frame.frame = 4242;
  frame.rigid_bodies.push_back({7, {1, 2, 3}, {0, 0, 0, 1}, 0.001f, true});
  frame.skeletons.push_back({1, 0, 3});
  for (int b = 1; b <= 3; ++b) {
    const float f = 0.1f * static_cast<float>(b);
    frame.bones.push_back({1 << 16 | b, {f, 2 * f, 3 * f}, {0.6f, 0, 0, 0.8f}, 0, true});
  }
  frame.timestamp = 12.5;
  frame.mid_exposure = 1;
  frame.data_received = 2;
  frame.transmitted = 3;
  frame.recording = true;
  return frame;
}

void expect_same_pose(const RigidBodyPose& a, const RigidBodyPose& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.orientation, b.orientation);
  EXPECT_EQ(a.tracked, b.tracked);
}

TEST(NatNetLayouts, FramesRoundTripInThe3xAnd41Layouts) {
  const FrameOfData sent = skeleton_frame();
  for (const Version v : {kV3, kV31, Version{4, 0, 0, 0}, kV41, Version{4, 2, 0, 0}}) {
    const auto bytes = encode_frame(sent, v);
    FrameOfData got;
    ASSERT_EQ(decode_frame(bytes, v, got), Rejection::none) << int(v.major) << "." << int(v.minor);
    EXPECT_EQ(got.frame, sent.frame);
    ASSERT_EQ(got.rigid_bodies.size(), 1u);
    expect_same_pose(got.rigid_bodies[0], sent.rigid_bodies[0]);
    ASSERT_EQ(got.skeletons.size(), 1u);
    EXPECT_EQ(got.skeletons[0].id, 1);
    ASSERT_EQ(got.bones.size(), 3u);
    for (std::size_t b = 0; b < 3; ++b) expect_same_pose(got.bones[b], sent.bones[b]);
    EXPECT_EQ(got.timestamp, 12.5);
    EXPECT_TRUE(got.recording);
  }
  // The layouts differ: a 4.1 frame read as 3.x (or back) does not decode cleanly.
  FrameOfData got;
  EXPECT_NE(decode_frame(encode_frame(sent, kV41), kV31, got), Rejection::none);
  EXPECT_NE(decode_frame(encode_frame(sent, kV31), kV41, got), Rejection::none);
}

TEST(NatNetLayouts, ModelDefinitionsRoundTripWithSkeletonBoneNames) {
  ModelDefinitions sent;
  sent.marker_sets = {"all"};
  sent.rigid_bodies.push_back({"Wand", 9, -1, {0, 0, 0}});
  SkeletonDescription skeleton{"Actor", 1, {}};
  skeleton.bones.push_back({"Actor_Hip", 1, 0, {0, 1, 0}});
  skeleton.bones.push_back({"Actor_Ab", 2, 1, {0, 0.1f, 0}});
  sent.skeletons.push_back(skeleton);
  for (const Version v : {kV3, Version{4, 0, 0, 0}, kV41, Version{4, 2, 0, 0}}) {
    ModelDefinitions got;
    ASSERT_EQ(decode_model_definitions(encode_model_definitions(sent, v), v, got), Rejection::none);
    EXPECT_EQ(got.marker_sets, sent.marker_sets);
    ASSERT_EQ(got.rigid_bodies.size(), 1u);
    EXPECT_EQ(got.rigid_bodies[0].name, "Wand");
    ASSERT_EQ(got.skeletons.size(), 1u);
    EXPECT_EQ(got.skeletons[0].name, "Actor");
    ASSERT_EQ(got.skeletons[0].bones.size(), 2u);
    EXPECT_EQ(got.skeletons[0].bones[1].name, "Actor_Ab");
    EXPECT_EQ(got.skeletons[0].bones[1].parent, 1);
  }
}

TEST(NatNetLayouts, ServerInfoRoundTrips) {
  ServerInfo sent;
  sent.application = "Test server";
  sent.natnet = kV41;
  sent.data_port = 40000;
  sent.multicast = false;
  ServerInfo got;
  ASSERT_EQ(decode_server_info(encode_server_info(sent), got), Rejection::none);
  EXPECT_EQ(got.application, sent.application);
  EXPECT_EQ(got.natnet, kV41);
  EXPECT_EQ(got.data_port, 40000);
  EXPECT_FALSE(got.multicast);
}

}  // namespace
}  // namespace mocapseg::drivers::natnet
