// BVH (Biovision hierarchy) reader and writer: the CMU takes as BVH conversions, turned into a
// Skeleton and Motion so that forward kinematics, features and the segmenters run on them
// unchanged, and frames of such a take written back as a BVH file (clips).
//
// Format read: HIERARCHY with one ROOT, nested JOINT and End Site blocks, each with OFFSET and
// (End Sites excepted) CHANNELS in the joint's own order; then MOTION, `Frames: N`,
// `Frame Time: seconds` and one line of values per frame. Line ends may be CRLF, LF or mixed
// (the CMU conversions mix them). Errors throw ParseError naming file:line; a truncated last
// frame is dropped with a warning in Motion::warnings, as the AMC reader does; NaN and
// infinities are rejected. Frame indices in messages are 0-based, as everywhere in mocapseg.
// Position channels are accepted on the ROOT only: Kinematics translates the root alone.
//
// From BVH joints to Kinematics bones. In BVH a joint's OFFSET is the vector from its parent
// joint, turned by the parent's rotation; its own CHANNELS turn its children. Kinematics turns
// bone i's offset by bone i's own rotation (end_i = end_parent + R_i * offset_i), so one bone per
// joint would rotate each offset by the wrong joint. Each BVH joint J therefore becomes two bones:
// - its segment: offset = J's OFFSET, no dofs, parent = the parent joint's rotation bone. Its
//   distal end is J, so it is named by the ASF bone that ends at J (tables below), else
//   "J.offset";
// - "J.rotation": zero offset, J's channels as dofs (left out when J has none), parent = J's
//   segment; J's children and End Sites hang from it.
// The ROOT is bone 0, "root": its channels as dofs, its OFFSET as Skeleton::root_position.
// An End Site is a segment only, named by the table or "J.end". Bone 0 and every segment's
// column in Kinematics' output is a BVH joint's (or End Site's) world position; features find
// their bones by ASF name, and the parent of a named segment is the rotation bone at the joint
// it starts from, so "proximal end = parent's column" holds.
//
// Rotations: a BVH joint's rotation channels, in degrees, apply intrinsically in the listed
// order: "Zrotation Xrotation Yrotation" gives R = Rz * Rx * Ry. Kinematics composes dofs as
// R = R_last * ... * R_first (Acclaim), so each joint's dofs, and its values in a Motion row,
// are stored in reverse of the file's order; C (Bone::axis) is the identity. Motion rows are
// therefore in the Skeleton's channel order, not the file's: joints in file order, each joint's
// values reversed.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "mocapseg/acclaim.hpp"

namespace mocapseg {

/// Metres per unit of the CMU BVH conversions (cgspeed): they keep the ASF's length unit,
/// inches / 0.45 (ASF `:units length 0.45`), so a femur of 7.3 units is 0.41 m and the
/// standing subject of 131_01, hips 16.9 units up, has them at 0.95 m.
inline constexpr double kCmuBvhMetresPerUnit = 0.0254 / 0.45;

/// One row of a joint-name table: the ASF bone whose distal end is at a BVH joint (or at that
/// joint's End Site).
struct BvhBoneName {
  std::string_view joint;
  bool end_site;
  std::string_view bone;
};

// The two cgspeed releases of the CMU conversions name their joints differently (and give
// "LeftShoulder" and "Neck" different meanings), hence one table each; a file is read with the
// table that matches more of its joint names. Joints that no ASF bone ends at are the
// zero-offset ones that only carry a rotation: LHipJoint, RHipJoint, the spine's
// lowerback / LowerBack, the neck's lowerneck / Neck, the collars LeftCollar / LeftShoulder,
// and the thumbs LThumb (whose End Site is lthumb's end). The ASF's upperback has no joint in
// either release (two spine segments for the ASF's three): Chest2 / Spine1, where the neck and
// collars branch off, is where thorax ends.
//
// | 3dsMax-friendly (131_01.bvh) | MotionBuilder-friendly | ASF bone ending there |
// |---|---|---|
// | LeftHip / RightHip | LeftUpLeg / RightUpLeg | lhipjoint / rhipjoint |
// | LeftKnee | LeftLeg | lfemur |
// | LeftAnkle | LeftFoot | ltibia |
// | LeftToe | LeftToeBase | lfoot |
// | LeftToe End Site | LeftToeBase End Site | ltoes |
// | Chest | Spine | lowerback |
// | Chest2 | Spine1 | thorax |
// | Neck | Neck1 | lowerneck |
// | Head | Head | upperneck |
// | Head End Site | Head End Site | head |
// | LeftShoulder | LeftArm | lclavicle |
// | LeftElbow | LeftForeArm | lhumerus |
// | LeftWrist | LeftHand | lradius |
// | lhand | LeftFingerBase | lwrist |
// | LFingers | LeftHandIndex1 | lhand |
// | LFingers End Site | LeftHandIndex1 End Site | lfingers |
// | LThumb End Site | LThumb End Site | lthumb |
// (right side likewise: Right*, R*, rhand; r* bones.)
// Neither release has a wrist segment: lhand / LeftFingerBase sits at OFFSET 0 from the wrist
// joint, so lwrist has length 0 and the lwrist distance feature equals lradius'.

inline constexpr std::array<BvhBoneName, 29> kCmuBvh3dsMaxNames = {{
    {"LeftHip", false, "lhipjoint"},      {"LeftKnee", false, "lfemur"},
    {"LeftAnkle", false, "ltibia"},       {"LeftToe", false, "lfoot"},
    {"LeftToe", true, "ltoes"},           {"RightHip", false, "rhipjoint"},
    {"RightKnee", false, "rfemur"},       {"RightAnkle", false, "rtibia"},
    {"RightToe", false, "rfoot"},         {"RightToe", true, "rtoes"},
    {"Chest", false, "lowerback"},        {"Chest2", false, "thorax"},
    {"Neck", false, "lowerneck"},         {"Head", false, "upperneck"},
    {"Head", true, "head"},               {"LeftShoulder", false, "lclavicle"},
    {"LeftElbow", false, "lhumerus"},     {"LeftWrist", false, "lradius"},
    {"lhand", false, "lwrist"},           {"LFingers", false, "lhand"},
    {"LFingers", true, "lfingers"},       {"LThumb", true, "lthumb"},
    {"RightShoulder", false, "rclavicle"}, {"RightElbow", false, "rhumerus"},
    {"RightWrist", false, "rradius"},     {"rhand", false, "rwrist"},
    {"RFingers", false, "rhand"},         {"RFingers", true, "rfingers"},
    {"RThumb", true, "rthumb"},
}};

inline constexpr std::array<BvhBoneName, 29> kCmuBvhMotionBuilderNames = {{
    {"LeftUpLeg", false, "lhipjoint"},       {"LeftLeg", false, "lfemur"},
    {"LeftFoot", false, "ltibia"},           {"LeftToeBase", false, "lfoot"},
    {"LeftToeBase", true, "ltoes"},          {"RightUpLeg", false, "rhipjoint"},
    {"RightLeg", false, "rfemur"},           {"RightFoot", false, "rtibia"},
    {"RightToeBase", false, "rfoot"},        {"RightToeBase", true, "rtoes"},
    {"Spine", false, "lowerback"},           {"Spine1", false, "thorax"},
    {"Neck1", false, "lowerneck"},           {"Head", false, "upperneck"},
    {"Head", true, "head"},                  {"LeftArm", false, "lclavicle"},
    {"LeftForeArm", false, "lhumerus"},      {"LeftHand", false, "lradius"},
    {"LeftFingerBase", false, "lwrist"},     {"LeftHandIndex1", false, "lhand"},
    {"LeftHandIndex1", true, "lfingers"},    {"LThumb", true, "lthumb"},
    {"RightArm", false, "rclavicle"},        {"RightForeArm", false, "rhumerus"},
    {"RightHand", false, "rradius"},         {"RightFingerBase", false, "rwrist"},
    {"RightHandIndex1", false, "rhand"},     {"RightHandIndex1", true, "rfingers"},
    {"RThumb", true, "rthumb"},
}};

struct BvhJoint {
  std::string name;  ///< as in the file
  int parent = -1;   ///< index into BvhTake::joints; -1 for the ROOT
  int bone = 0;      ///< the Skeleton bone whose distal end is this joint (its Kinematics column)
};

/// What a BVH file holds besides its frames, to write frames of the take as a BVH file again.
struct BvhLayout {
  std::string hierarchy;        ///< the file's text before its MOTION keyword, verbatim
  std::vector<int> file_order;  ///< per value of a frame line, its channel in a Motion row
  double frame_time = 0;        ///< seconds per frame ('Frame Time:')
};

struct BvhTake {
  Skeleton skeleton;
  Motion motion;                 ///< rows in the Skeleton's channel order (see above)
  std::vector<BvhJoint> joints;  ///< in file order; joints[0] is the ROOT
  BvhLayout layout;              ///< its hierarchy text, value order and Frame Time
  [[nodiscard]] double frame_time() const { return layout.frame_time; }
  [[nodiscard]] double fps() const { return 1.0 / layout.frame_time; }
};

/// Reads a BVH file. Throws ParseError on malformed content and on a file that is not text (as
/// read_amc says), std::runtime_error when the file cannot be opened, std::invalid_argument
/// unless metres_per_unit is positive and finite.
/// Motion::warnings names a truncated last frame and fewer frames than declared. The rate is
/// no warning: BvhTake::fps() is the rate the segmenter's parameters are scaled to.
[[nodiscard]] BvhTake read_bvh(const std::string& path,
                               double metres_per_unit = kCmuBvhMetresPerUnit);
[[nodiscard]] BvhTake parse_bvh(std::string_view text, const std::string& source,
                                double metres_per_unit = kCmuBvhMetresPerUnit);

/// Writes `rows` (frames in a Motion's channel order) as a BVH file of `layout`'s take: its
/// hierarchy, then MOTION, the frame count, its Frame Time and one line per frame in the file's
/// value order. Values are written in the shortest form that reads back to the same double, so
/// parse_bvh of the output returns `rows` exactly. Throws std::invalid_argument when a row has
/// not as many values as a frame line.
void write_bvh(std::ostream& out, const BvhLayout& layout,
               const Eigen::Ref<const ChannelRows>& rows);

}  // namespace mocapseg
