#include "mocapseg/bvh.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>

#include "data_paths.hpp"
#include "mocapseg/features.hpp"
#include "mocapseg/kinematics.hpp"

namespace mocapseg {
namespace {

using Eigen::Vector3d;
using mocapseg::testing::data_path;

constexpr double kPi = 3.14159265358979323846;

#define REQUIRE_BVH(file)                                                         \
  do {                                                                            \
    if (!std::filesystem::exists(data_path(file)))                                \
      GTEST_SKIP() << data_path(file) << " not found (shared data folder, bvh/)"; \
  } while (false)

/// A root with a translated and rotated pose, a spine joint with two rotations (their order
/// matters), two arms branching from it and End Sites. Frame 0 (line 33) is the rest pose, line 34
/// is frame 1 (every line number below is counted in this text).
constexpr const char* kTinyBvh =
    "HIERARCHY\n"                                                                 // 1
    "ROOT Hips\n"                                                                 // 2
    "{\n"                                                                         // 3
    "  OFFSET 1 2 3\n"                                                            // 4
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"  // 5
    "  JOINT Chest\n"                                                             // 6
    "  {\n"                                                                       // 7
    "    OFFSET 0 10 0\n"                                                         // 8
    "    CHANNELS 3 Zrotation Xrotation Yrotation\n"                              // 9
    "    JOINT LeftArm\n"                                                         // 10
    "    {\n"                                                                     // 11
    "      OFFSET 5 0 0\n"                                                        // 12
    "      CHANNELS 3 Zrotation Yrotation Xrotation\n"                            // 13
    "      End Site\n"                                                            // 14
    "      {\n"                                                                   // 15
    "        OFFSET 0 -4 0\n"                                                     // 16
    "      }\n"                                                                   // 17
    "    }\n"                                                                     // 18
    "    JOINT RightArm\n"                                                        // 19
    "    {\n"                                                                     // 20
    "      OFFSET -5 0 0\n"                                                       // 21
    "      CHANNELS 3 Zrotation Yrotation Xrotation\n"                            // 22
    "      End Site\n"                                                            // 23
    "      {\n"                                                                   // 24
    "        OFFSET 0 -4 0\n"                                                     // 25
    "      }\n"                                                                   // 26
    "    }\n"                                                                     // 27
    "  }\n"                                                                       // 28
    "}\n"                                                                         // 29
    "MOTION\n"                                                                    // 30
    "Frames: 2\n"                                                                 // 31
    "Frame Time: 0.01\n"                                                          // 32
    "0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"                                             // 33
    "10 20 30 90 0 0 90 90 0 0 0 90 0 0 0\n";                                     // 34

std::string replace_line(const std::string& text, int line, const std::string& with) {
  std::size_t begin = 0;
  for (int i = 1; i < line; ++i) begin = text.find('\n', begin) + 1;
  const std::size_t end = text.find('\n', begin);
  return text.substr(0, begin) + with + text.substr(end);
}

void expect_near(const Vector3d& actual, const Vector3d& expected, const std::string& what) {
  EXPECT_LT((actual - expected).norm(), 1e-9)
      << what << ": got " << actual.transpose() << ", expected " << expected.transpose();
}

/// Expects a ParseError whose what() starts with "tiny.bvh:<line>:" and contains `message`.
void expect_parse_error(const std::string& text, int line, const std::string& message) {
  try {
    (void)parse_bvh(text, "tiny.bvh");
    ADD_FAILURE() << "no ParseError; expected line " << line << ": " << message;
  } catch (const ParseError& error) {
    EXPECT_EQ(error.file(), "tiny.bvh");
    EXPECT_EQ(error.line(), line) << error.what();
    const std::string what = error.what();
    EXPECT_EQ(what.rfind("tiny.bvh:" + std::to_string(line) + ": ", 0), 0U) << what;
    EXPECT_NE(what.find(message), std::string::npos) << what;
  }
}

TEST(BvhReader, TinyTakeStructure) {
  const BvhTake take = parse_bvh(kTinyBvh, "tiny.bvh", 1.0);
  EXPECT_DOUBLE_EQ(take.frame_time(), 0.01);
  EXPECT_DOUBLE_EQ(take.fps(), 100.0);
  EXPECT_TRUE(take.motion.warnings.empty());  // 100 fps is a rate, not a fault
  ASSERT_EQ(take.motion.frames(), 2);
  ASSERT_EQ(take.joints.size(), 4U);
  EXPECT_EQ(take.joints[0].name, "Hips");
  EXPECT_EQ(take.joints[2].name, "LeftArm");
  EXPECT_EQ(take.joints[2].parent, 1);
  EXPECT_EQ(take.joints[0].bone, 0);
  const Skeleton& skeleton = take.skeleton;
  EXPECT_EQ(skeleton.channels, 15);
  EXPECT_EQ(skeleton.name, "tiny");
  // Arms are MotionBuilder names: LeftArm ends the left clavicle. Chest is in neither table
  // under that release, so it keeps its own name.
  EXPECT_EQ(skeleton.find("lclavicle"), take.joints[2].bone);
  EXPECT_EQ(skeleton.find("rclavicle"), take.joints[3].bone);
  EXPECT_EQ(skeleton.find("Chest.offset"), take.joints[1].bone);
  EXPECT_GE(skeleton.find("Chest.rotation"), 0);
  EXPECT_GE(skeleton.find("LeftArm.end"), 0);
  // Parents precede children and channels are numbered in bone order.
  int channel = 0;
  for (std::size_t i = 0; i < skeleton.bones.size(); ++i) {
    EXPECT_LT(skeleton.bones[i].parent, static_cast<int>(i));
    EXPECT_EQ(skeleton.bones[i].first_channel, channel);
    EXPECT_TRUE(skeleton.bones[i].axis.isIdentity());
    channel += static_cast<int>(skeleton.bones[i].dofs.size());
  }
  // Each joint's values are stored reversed, to match its reversed dofs.
  const std::vector<Dof> root_dofs = {Dof::rx, Dof::ry, Dof::rz, Dof::tz, Dof::ty, Dof::tx};
  EXPECT_EQ(skeleton.bones[0].dofs, root_dofs);
  const double root_row[] = {0, 0, 90, 30, 20, 10};
  for (int c = 0; c < 6; ++c) EXPECT_EQ(take.motion.channels(1, c), root_row[c]) << c;
}

TEST(BvhReader, TinyTakeKnownPose) {
  const BvhTake take = parse_bvh(kTinyBvh, "tiny.bvh", 1.0);
  const Kinematics kinematics(take.skeleton);
  JointPositions positions(3, kinematics.joints());
  const auto at = [&](int joint) {
    return Vector3d(positions.col(take.joints[static_cast<std::size_t>(joint)].bone));
  };
  const auto end_of = [&](const char* bone) {
    return Vector3d(positions.col(take.skeleton.index_of(bone)));
  };

  kinematics.pose(take.motion.channels.row(0).data(), positions);  // rest: sums of offsets
  expect_near(at(0), {1, 2, 3}, "rest Hips");
  expect_near(at(1), {1, 12, 3}, "rest Chest");
  expect_near(at(2), {6, 12, 3}, "rest LeftArm");
  expect_near(end_of("LeftArm.end"), {6, 8, 3}, "rest LeftArm End Site");
  expect_near(at(3), {-4, 12, 3}, "rest RightArm");

  // Frame 1, by hand from the BVH definition (p_joint = p_parent + W_parent * OFFSET,
  // W_joint = W_parent * R_first * R_second * R_third):
  // Hips at (1,2,3) + (10,20,30); W_hips = Rz(90).
  // Chest = Hips + Rz(90) (0,10,0) = (11,22,33) + (-10,0,0). R_chest = Rz(90) Rx(90) (listed
  //   order "Zrotation Xrotation Yrotation"), so W_chest = Rz(180) Rx(90).
  // LeftArm = Chest + W_chest (5,0,0) = (1,22,33) + (-5,0,0); (the reverse order, Rx Rz, would
  //   put it at (1,22,38)). R_left = Rx(90) (its last channel), W_left = Rz(180) Rx(180).
  // LeftArm End Site = LeftArm + W_left (0,-4,0) = (-4,22,33) + (0,-4,0).
  // RightArm = Chest + W_chest (-5,0,0) = (1,22,33) + (5,0,0): a sibling gets the same parent
  //   rotation. Its End Site = RightArm + W_chest (0,-4,0) = (6,22,33) + (0,0,-4).
  kinematics.pose(take.motion.channels.row(1).data(), positions);
  expect_near(at(0), {11, 22, 33}, "Hips");
  expect_near(at(1), {1, 22, 33}, "Chest");
  expect_near(at(2), {-4, 22, 33}, "LeftArm");
  expect_near(end_of("LeftArm.end"), {-4, 18, 33}, "LeftArm End Site");
  expect_near(at(3), {6, 22, 33}, "RightArm");
  expect_near(end_of("RightArm.end"), {6, 22, 29}, "RightArm End Site");
}

TEST(BvhReader, UnitsScaleOffsetsAndRootTranslation) {
  const BvhTake take = parse_bvh(kTinyBvh, "tiny.bvh", 0.5);
  const Kinematics kinematics(take.skeleton);
  JointPositions positions(3, kinematics.joints());
  kinematics.pose(take.motion.channels.row(1).data(), positions);
  expect_near(positions.col(take.joints[2].bone), Vector3d(-4, 22, 33) * 0.5,
              "LeftArm, half units");
  EXPECT_THROW((void)parse_bvh(kTinyBvh, "tiny.bvh", 0.0), std::invalid_argument);
}

TEST(BvhReader, MixedLineEndsAndLayout) {
  // CRLF on some lines, LF on others, tabs, and braces sharing a line with their keyword.
  const std::string text =
      "HIERARCHY\r\nROOT Hips {\r\n\tOFFSET 1 2 3\n\tCHANNELS 6 Xposition Yposition Zposition "
      "Zrotation Yrotation Xrotation\r\n\tJOINT Chest\n\t{ OFFSET 0 10 0\r\n"
      "CHANNELS 3 Zrotation Xrotation Yrotation\n\t\tJOINT LeftArm\r\n{\nOFFSET 5 0 0\n"
      "CHANNELS 3 Zrotation Yrotation Xrotation\r\nEnd Site { OFFSET 0 -4 0 }\n}\r\n"
      "JOINT RightArm { OFFSET -5 0 0 CHANNELS 3 Zrotation Yrotation Xrotation\n"
      "End Site\r\n{\r\nOFFSET 0 -4 0\r\n}\r\n}\n}\r\n}\r\nMOTION\r\nFrames: 2\nFrame Time: .01\r\n"
      "0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\r\n10 20 30 90 0 0 90 90 0 0 0 90 0 0 0";
  const BvhTake mixed = parse_bvh(text, "mixed.bvh", 1.0);
  const BvhTake plain = parse_bvh(kTinyBvh, "tiny.bvh", 1.0);
  EXPECT_DOUBLE_EQ(mixed.frame_time(), 0.01);
  ASSERT_EQ(mixed.skeleton.bones.size(), plain.skeleton.bones.size());
  EXPECT_EQ(mixed.motion.channels, plain.motion.channels);
  for (std::size_t i = 0; i < plain.skeleton.bones.size(); ++i) {
    EXPECT_EQ(mixed.skeleton.bones[i].name, plain.skeleton.bones[i].name);
    EXPECT_EQ(mixed.skeleton.bones[i].offset, plain.skeleton.bones[i].offset);
  }
}

TEST(BvhReader, MalformedFilesNameTheLine) {
  const std::string tiny = kTinyBvh;
  // Missing MOTION: the hierarchy ends the file (its last line is 29).
  expect_parse_error(tiny.substr(0, tiny.find("MOTION")), 29, "expected 'MOTION'");
  expect_parse_error(replace_line(tiny, 30, "MOTON"), 30, "expected 'MOTION'");
  // Wrong value count in a frame that is not the last.
  expect_parse_error(replace_line(tiny, 33, "0 0 0 0 0 0 0 0 0 0 0 0 0 0"), 33,
                     "expected 15 values in frame 0, got 14");
  expect_parse_error(replace_line(tiny, 34, "10 20 30 90 0 0 90 90 0 0 0 90 0 0 0 7"), 34,
                     "expected 15 values in frame 1, got 16");
  // NaN and infinity, named with their joint and channel.
  expect_parse_error(replace_line(tiny, 33, "0 0 0 0 0 0 0 nan 0 0 0 0 0 0 0"), 33,
                     "value 8 (Chest Xrotation) of frame 0, got 'nan'");
  expect_parse_error(replace_line(tiny, 34, "10 20 30 90 0 0 90 90 0 0 0 90 0 0 inf"), 34,
                     "got 'inf'");
  expect_parse_error(replace_line(tiny, 16, "        OFFSET 0 nan 0"), 16, "got 'nan'");
  // Hierarchy mistakes.
  expect_parse_error(replace_line(tiny, 9, "    CHANNELS 3 Zrotation Xrotation Wrotation"), 9,
                     "got 'Wrotation'");
  expect_parse_error(replace_line(tiny, 13, "      CHANNELS 3 Xposition Yrotation Xrotation"), 13,
                     "only the ROOT may translate");
  expect_parse_error(replace_line(tiny, 19, "    JOINT LeftArm"), 19, "defined twice");
  expect_parse_error(replace_line(tiny, 12, "      OFFSET 5 0"), 13, "got 'CHANNELS'");
  expect_parse_error(replace_line(tiny, 32, "Frame Time: 0"), 32, "positive 'Frame Time:'");
  expect_parse_error(replace_line(tiny, 31, "Frames: 1"), 34, "more frames than 'Frames: 1'");
  expect_parse_error(replace_line(tiny, 1, "HIERARCHIE"), 1, "expected 'HIERARCHY'");
  try {  // an empty file has no line to name
    (void)parse_bvh("", "empty.bvh");
    ADD_FAILURE() << "no ParseError for an empty file";
  } catch (const ParseError& error) {
    EXPECT_EQ(error.line(), 0);
    EXPECT_EQ(std::string(error.what()).rfind("empty.bvh: expected 'HIERARCHY'", 0), 0u) << error.what();
  }
}

TEST(BvhReader, TruncatedLastFrameIsDroppedWithAWarning) {
  const std::string tiny = replace_line(kTinyBvh, 32, "Frame Time: 0.0083333");  // 120 fps
  for (const std::string& cut :
       {std::string("10 20 30 90 0 0 90"), std::string("10 20 30 90 0 0 90 90 0 0 0 90 0 0 -")}) {
    const BvhTake take = parse_bvh(replace_line(tiny, 34, cut), "tiny.bvh");
    EXPECT_EQ(take.motion.frames(), 1) << cut;
    ASSERT_EQ(take.motion.warnings.size(), 1U) << cut;
    EXPECT_EQ(take.motion.warnings[0].rfind("tiny.bvh:34: frame 1 is truncated", 0), 0U)
        << take.motion.warnings[0];
  }
  // A file cut at a line end: fewer frames than declared, also a warning.
  const BvhTake short_take = parse_bvh(tiny.substr(0, tiny.rfind("10 20")), "tiny.bvh");
  EXPECT_EQ(short_take.motion.frames(), 1);
  ASSERT_EQ(short_take.motion.warnings.size(), 1U);
  EXPECT_NE(short_take.motion.warnings[0].find("ends after 1 frames"), std::string::npos)
      << short_take.motion.warnings[0];
  // Nothing but a truncated frame is not a take.
  expect_parse_error(tiny.substr(0, tiny.find("0 0 0 0 0 0 0 0 0 0 0 0 0 0 0") + 5), 33,
                     "at least one complete frame");
}

// Regression: the reader slurped the file whole before parsing it, so /dev/zero (or a sparse file
// of zeros) grew memory without bound and never ended; it now stops at the first NUL byte.
TEST(BvhReader, DevZeroIsRefusedAsBinaryAtItsFirstByte) {
  if (!std::filesystem::exists("/dev/zero")) GTEST_SKIP() << "no /dev/zero";
  try {
    (void)read_bvh("/dev/zero");
    ADD_FAILURE() << "no ParseError for /dev/zero";
  } catch (const ParseError& error) {
    EXPECT_EQ(std::string(error.what()),
              "/dev/zero:1: expected text, got a NUL byte at column 1 (a binary file?)");
  }
}

/// A ROOT with `joints` children, each a JOINT with three rotations and an End Site; one frame.
std::string wide_hierarchy(int joints) {
  std::ostringstream text;
  text << "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\n"
       << "CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n";
  for (int j = 0; j < joints; ++j)
    text << "JOINT J" << j << "\n{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n"
         << "End Site\n{\nOFFSET 0 1 0\n}\n}\n";
  text << "}\nMOTION\nFrames: 1\nFrame Time: 0.0083333\n0";
  for (int v = 1; v < 6 + 3 * joints; ++v) text << " 0";
  text << "\n";
  return text.str();
}

// Each joint's name is looked up in a map, not compared with every joint before it (40,000
// joints took 12 s; the cost is measured by hand, a test asserts no time): a wide hierarchy
// parses whole, and a joint defined twice is still named with the line of its first definition.
TEST(BvhReader, AWideHierarchyParsesAndAJointDefinedTwiceIsNamed) {
  const BvhTake take = parse_bvh(wide_hierarchy(10000), "wide.bvh");
  EXPECT_EQ(take.skeleton.bones.size(), 1U + 3U * 10000U);
  expect_parse_error(replace_line(wide_hierarchy(3), 15, "JOINT J0"), 15,
                     "joint 'J0' is defined twice (first on line 6)");
}

struct SharedBvh {
  const char* file;
  int frames;
};
constexpr SharedBvh kSharedBvh[] = {{"bvh/131_01.bvh", 994}, {"bvh/131_03.bvh", 1102}};

TEST(BvhReader, SharedTakesParse) {
  for (const SharedBvh& shared : kSharedBvh) {
    REQUIRE_BVH(shared.file);
    const BvhTake take = read_bvh(data_path(shared.file));
    EXPECT_EQ(take.motion.frames(), shared.frames) << shared.file;
    EXPECT_NEAR(take.frame_time(), 0.0083333, 1e-12) << shared.file;
    EXPECT_NEAR(take.fps(), 120.0, 0.001) << shared.file;
    EXPECT_TRUE(take.motion.warnings.empty()) << shared.file;
    EXPECT_EQ(take.joints.size(), 31U) << shared.file;  // CMU's 31 joints
    EXPECT_EQ(take.skeleton.channels, 96) << shared.file;
    EXPECT_TRUE(take.motion.channels.allFinite()) << shared.file;
    // Every bone the features use is there, at the joint the table says.
    EXPECT_EQ(take.skeleton.index_of("lfemur"), take.joints[3].bone) << shared.file;  // LeftKnee
    EXPECT_EQ(take.joints[3].name, "LeftKnee");
  }
}

TEST(BvhReader, SharedTakesBoneLengthsPreservedAndStanding) {
  for (const SharedBvh& shared : kSharedBvh) {
    REQUIRE_BVH(shared.file);
    const BvhTake take = read_bvh(data_path(shared.file));
    const Skeleton& skeleton = take.skeleton;
    const Kinematics kinematics(skeleton);
    JointPositions positions(3, kinematics.joints());
    const int ltoes = skeleton.index_of("ltoes"), rtoes = skeleton.index_of("rtoes");
    for (int frame = 0; frame < take.motion.frames(); ++frame) {
      kinematics.pose(take.motion.channels.row(frame).data(), positions);
      for (std::size_t i = 1; i < skeleton.bones.size(); ++i) {
        const mocapseg::Bone& b = skeleton.bones[i];
        const double length =
            (positions.col(static_cast<Eigen::Index>(i)) - positions.col(b.parent)).norm();
        ASSERT_NEAR(length, b.offset.norm(), 1e-9)
            << shared.file << " " << b.name << ", frame " << frame;
      }
      if (frame == 0) {  // both takes start standing: the default units put the hips ~0.95 m
        const double floor = std::min(positions(1, ltoes), positions(1, rtoes));
        EXPECT_NEAR(positions(1, 0) - floor, 0.95, 0.1) << shared.file;
        EXPECT_NEAR(floor, 0.0, 0.1) << shared.file;
      }
    }
  }
}

TEST(BvhReader, SharedTakesFeaturesInRange) {
  for (const SharedBvh& shared : kSharedBvh) {
    REQUIRE_BVH(shared.file);
    const BvhTake take = read_bvh(data_path(shared.file));
    TakeFeatures features;
    ASSERT_NO_THROW(features = compute_features(take.skeleton, take.motion)) << shared.file;
    ASSERT_EQ(features.frames(), shared.frames);
    EXPECT_TRUE(features.angles.allFinite() && features.distances.allFinite()) << shared.file;
    EXPECT_GE(features.angles.minCoeff(), 0.0) << shared.file;
    EXPECT_LE(features.angles.maxCoeff(), kPi) << shared.file;
    EXPECT_GT(features.distances.minCoeff(), 0.0) << shared.file;  // no limb end at the root
    EXPECT_LT(features.distances.maxCoeff(), 1.5) << shared.file;  // a person, in metres
  }
}

}  // namespace
}  // namespace mocapseg

// The BVH writer: the take's own hierarchy, then its frames in the file's value order.
namespace mocapseg {
namespace {

TEST(BvhWriter, WritesTheFileItReadFrameForFrame) {
  const BvhTake take = parse_bvh(kTinyBvh, "tiny.bvh", 1.0);
  std::ostringstream written;
  write_bvh(written, take.layout, take.motion.channels);
  // The tiny take's values are integers, which the shortest form writes as they were.
  EXPECT_EQ(written.str(), kTinyBvh);
}

TEST(BvhWriter, WhatItWritesReadsBackToTheSameTakeAndValues) {
  const BvhTake take = parse_bvh(kTinyBvh, "tiny.bvh", 1.0);
  ChannelRows rows = take.motion.channels;
  rows(1, 0) = 0.1 + 0.2;  // values whose shortest decimal form is long
  rows(1, 14) = -1.0 / 3.0;
  std::ostringstream written;
  write_bvh(written, take.layout, rows.bottomRows(1));
  const BvhTake back = parse_bvh(written.str(), "clip.bvh", 1.0);
  ASSERT_EQ(back.motion.frames(), 1);
  EXPECT_TRUE(back.motion.channels.row(0) == rows.row(1));
  EXPECT_EQ(back.frame_time(), take.frame_time());
  ASSERT_EQ(back.skeleton.bones.size(), take.skeleton.bones.size());
  for (std::size_t i = 0; i < take.skeleton.bones.size(); ++i)
    EXPECT_EQ(back.skeleton.bones[i].name, take.skeleton.bones[i].name);
  EXPECT_THROW(write_bvh(written, take.layout, ChannelRows::Zero(1, 14)), std::invalid_argument);
}

TEST(BvhWriter, KeepsAHierarchyWhoseLastBraceSharesTheMotionLine) {
  std::string text = kTinyBvh;
  const std::size_t motion = text.find("}\nMOTION");
  text.replace(motion, 8, "} MOTION");
  const BvhTake take = parse_bvh(text, "shared-line.bvh", 1.0);
  std::ostringstream written;
  write_bvh(written, take.layout, take.motion.channels);
  EXPECT_EQ(written.str().substr(0, motion + 2), text.substr(0, motion + 2));
  const BvhTake back = parse_bvh(written.str(), "written.bvh", 1.0);
  EXPECT_TRUE(back.motion.channels == take.motion.channels);
  EXPECT_EQ(back.skeleton.bones.size(), take.skeleton.bones.size());
}

TEST(BvhWriter, ASharedTakeReadsBackUnchanged) {
  REQUIRE_BVH("bvh/131_01.bvh");
  const BvhTake take = read_bvh(data_path("bvh/131_01.bvh"));
  std::ostringstream written;
  write_bvh(written, take.layout, take.motion.channels);
  const BvhTake back = parse_bvh(written.str(), "written.bvh");
  EXPECT_TRUE(back.motion.channels == take.motion.channels);
  EXPECT_EQ(back.frame_time(), take.frame_time());
}

}  // namespace
}  // namespace mocapseg
