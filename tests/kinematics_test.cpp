// Tests of forward kinematics (bone lengths, a pose checked by hand, units) and of the two
// feature sets (ranges, straight and right-angled elbows).
#include "mocapseg/kinematics.hpp"

#include <gtest/gtest.h>

#include "data_paths.hpp"

#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "mocapseg/acclaim.hpp"
#include "mocapseg/features.hpp"

namespace {

using Eigen::Vector3d;
using mocapseg::JointPositions;
using mocapseg::Kinematics;
using mocapseg::Motion;
using mocapseg::Skeleton;

constexpr double kPi = std::numbers::pi;
constexpr double kMetresPerUnit = 0.0254 / 0.45;  // CMU: inches, ':units length 0.45'

const std::filesystem::path& cmu_dir() {
  static const std::filesystem::path dir = std::filesystem::path(MOCAPSEG_DATA_DIR) / "cmu";
  return dir;
}


const Skeleton& skeleton13() {
  static const Skeleton skeleton = mocapseg::read_asf((cmu_dir() / "13.asf").string());
  return skeleton;
}

const Motion& motion13_30() {
  static const Motion motion =
      mocapseg::read_amc((cmu_dir() / "13_30.amc").string(), skeleton13());
  return motion;
}

int bone(const Skeleton& skeleton, std::string_view name) { return skeleton.index_of(name); }

void expect_near(const Vector3d& actual, const Vector3d& expected, double tolerance,
                 const std::string& what) {
  EXPECT_LT((actual - expected).norm(), tolerance)
      << what << ": got (" << actual.transpose() << "), expected (" << expected.transpose()
      << ")";
}

// A 3-bone skeleton: root -> upper -> lower. 'upper' points along +x, 10 units long, with local
// axes C = Rz(90 deg) and dofs rx ry rz; 'lower' points along +z, 5 units long, no dofs.
constexpr std::string_view kTinyAsf =
    ":version 1.10\n"
    ":name tiny\n"
    ":units\n"
    "  mass 1.0\n"
    "  length 0.45\n"
    "  angle deg\n"
    ":root\n"
    "  order TX TY TZ RX RY RZ\n"
    "  axis XYZ\n"
    "  position 0 0 0\n"
    "  orientation 0 0 0\n"
    ":bonedata\n"
    "  begin\n"
    "    id 1\n"
    "    name upper\n"
    "    direction 1 0 0\n"
    "    length 10\n"
    "    axis 0 0 90 XYZ\n"
    "    dof rx ry rz\n"
    "  end\n"
    "  begin\n"
    "    id 2\n"
    "    name lower\n"
    "    direction 0 0 1\n"
    "    length 5\n"
    "    axis 0 0 0 XYZ\n"
    "  end\n"
    ":hierarchy\n"
    "  begin\n"
    "    root upper\n"
    "    upper lower\n"
    "  end\n";

constexpr std::string_view kTinyAmc =
    ":FULLY-SPECIFIED\n"
    ":DEGREES\n"
    "1\n"
    "root 1 2 3 0 0 0\n"
    "upper 90 0 0\n"
    "2\n"
    "root 0 0 0 0 0 90\n"
    "upper 90 0 0\n"
    "3\n"
    "root 0 0 0 0 0 0\n"
    "upper 90 0 90\n";

TEST(Kinematics, HandCheckedPose) {
  const Skeleton skeleton = mocapseg::parse_asf(kTinyAsf, "tiny.asf");
  const Motion motion = mocapseg::parse_amc(kTinyAmc, skeleton, "tiny.amc");
  ASSERT_EQ(motion.frames(), 3);
  const Kinematics kinematics(skeleton);
  ASSERT_EQ(kinematics.joints(), 3);
  const int upper = bone(skeleton, "upper"), lower = bone(skeleton, "lower");
  const double s = kMetresPerUnit;
  JointPositions positions(3, kinematics.joints());

  // Rotations used below (column vectors, right-handed): Rz(90) maps x->y, y->-x; Ry(90) maps
  // x->-z, z->x. A rotation conjugated by C turns about C's image of its axis:
  // C Rx(a) C^-1 = rotation by a about C x = Rz(90) x = y, i.e. Ry(a).

  // Frame 1: root translated by (1, 2, 3) units, no root rotation; upper rx = 90.
  // upper's local rotation = C Rx(90) C^-1 = Ry(90); world = Ry(90) (the root adds nothing).
  // upper end = root + Ry(90) (10 s, 0, 0) = root + (0, 0, -10 s).
  // lower (no dofs): world = Ry(90); end = upper end + Ry(90) (0, 0, 5 s) = upper + (5 s, 0, 0).
  kinematics.pose(motion.channels.row(0).data(), positions);
  const Vector3d root1(1 * s, 2 * s, 3 * s);
  expect_near(positions.col(0), root1, 1e-12, "frame 1 root");
  expect_near(positions.col(upper), root1 + Vector3d(0, 0, -10 * s), 1e-12, "frame 1 upper");
  expect_near(positions.col(lower), root1 + Vector3d(5 * s, 0, -10 * s), 1e-12, "frame 1 lower");

  // Frame 2: root rz = 90 at the origin; upper rx = 90 as before.
  // upper world = Rz(90) Ry(90) (parent first): end = Rz(90) (0, 0, -10 s) = (0, 0, -10 s).
  // lower end = upper end + Rz(90) Ry(90) (0, 0, 5 s) = upper end + Rz(90) (5 s, 0, 0)
  //           = upper end + (0, 5 s, 0).
  // (The wrong composition Ry(90) Rz(90) would put upper's end at (0, 10 s, 0).)
  kinematics.pose(motion.channels.row(1).data(), positions);
  expect_near(positions.col(0), Vector3d::Zero(), 1e-12, "frame 2 root");
  expect_near(positions.col(upper), Vector3d(0, 0, -10 * s), 1e-12, "frame 2 upper");
  expect_near(positions.col(lower), Vector3d(0, 5 * s, -10 * s), 1e-12, "frame 2 lower");

  // Frame 3: upper rx = 90, rz = 90; dofs apply in the listed order, M = Rz(90) Rx(90).
  // local = C M C^-1 = Rz(90) [Rz(90) Rx(90) Rz(-90)] = Rz(90) Ry(90): the same world rotation
  // as frame 2, so the same positions. (The wrong order M = Rx(90) Rz(90) gives local =
  // Rz(90) Rx(90), which puts upper's end at (0, 10 s, 0).)
  kinematics.pose(motion.channels.row(2).data(), positions);
  expect_near(positions.col(upper), Vector3d(0, 0, -10 * s), 1e-12, "frame 3 upper");
  expect_near(positions.col(lower), Vector3d(0, 5 * s, -10 * s), 1e-12, "frame 3 lower");
}

TEST(Kinematics, RootTranslationInMetres) {
  const Skeleton skeleton = mocapseg::parse_asf(kTinyAsf, "tiny.asf");
  EXPECT_DOUBLE_EQ(skeleton.metres_per_unit, kMetresPerUnit);
  const Kinematics kinematics(skeleton);
  JointPositions positions(3, kinematics.joints());
  const double channels[] = {45, -90, 4.5, 0, 0, 0, 0, 0, 0};
  kinematics.pose(channels, positions);
  // 45 units = 45 * 0.0254 / 0.45 m = 2.54 m; -90 units = -5.08 m; 4.5 units = 0.254 m.
  expect_near(positions.col(0), Vector3d(2.54, -5.08, 0.254), 1e-12, "root");

  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Kinematics cmu(skeleton13());
  JointPositions cmu_positions(3, cmu.joints());
  const Motion& motion = motion13_30();
  for (int frame : {0, 1000, motion.frames() - 1}) {
    cmu.pose(motion.channels.row(frame).data(), cmu_positions);
    const Vector3d units(motion.channels(frame, 0), motion.channels(frame, 1),
                         motion.channels(frame, 2));
    expect_near(cmu_positions.col(0), units * kMetresPerUnit, 1e-12,
                "13_30 root, frame " + std::to_string(frame + 1));
  }
}

TEST(Kinematics, RestPoseEndsAreParentEndsPlusOffsets) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton& skeleton = skeleton13();
  const Kinematics kinematics(skeleton);
  JointPositions positions(3, kinematics.joints());
  const std::vector<double> zeros(static_cast<std::size_t>(skeleton.channels), 0.0);
  kinematics.pose(zeros.data(), positions);
  // With every dof zero each local rotation is C I C^-1 = I: ends are sums of rest offsets.
  for (std::size_t i = 1; i < skeleton.bones.size(); ++i) {
    const mocapseg::Bone& b = skeleton.bones[i];
    expect_near(positions.col(static_cast<Eigen::Index>(i)),
                positions.col(b.parent) + b.offset, 1e-12, b.name);
  }
}

TEST(Kinematics, BoneLengthsPreservedInEveryFrame) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton& skeleton = skeleton13();
  const Motion& motion = motion13_30();
  ASSERT_EQ(motion.frames(), 2465);
  const Kinematics kinematics(skeleton);
  ASSERT_EQ(kinematics.joints(), 31);
  JointPositions positions(3, kinematics.joints());
  int checked = 0;
  for (int frame = 0; frame < motion.frames(); ++frame) {
    kinematics.pose(motion.channels.row(frame).data(), positions);
    for (std::size_t i = 1; i < skeleton.bones.size(); ++i) {
      const mocapseg::Bone& b = skeleton.bones[i];
      const double length =
          (positions.col(static_cast<Eigen::Index>(i)) - positions.col(b.parent)).norm();
      ASSERT_NEAR(length, b.offset.norm(), 1e-9) << b.name << ", frame " << frame + 1;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 2465 * 30);
}

// ---------------------------------------------------------------------------------------------
// Features.

TEST(Features, RangesOnRealTakes) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const mocapseg::TakeFeatures features = mocapseg::compute_features(skeleton13(), motion13_30());
  ASSERT_EQ(features.frames(), 2465);
  EXPECT_TRUE(features.angles.allFinite());
  EXPECT_TRUE(features.distances.allFinite());
  EXPECT_GE(features.angles.minCoeff(), 0.0);
  EXPECT_LE(features.angles.maxCoeff(), kPi);
  EXPECT_GE(features.distances.minCoeff(), 0.0);
  // A walking/jumping take really moves the elbows and keeps the hands off the root.
  EXPECT_GT(features.angles.col(0).maxCoeff(), 0.3);
  EXPECT_GT(features.distances.col(2).minCoeff(), 0.05);
  const std::pair<const char*, const char*> takes[] = {{"14.asf", "14_14.amc"},
                                                      {"86.asf", "86_01.amc"}};
  for (const auto& [asf, amc] : takes) {
    const Skeleton skeleton = mocapseg::read_asf((cmu_dir() / asf).string());
    const Motion motion = mocapseg::read_amc((cmu_dir() / amc).string(), skeleton, 500);
    const mocapseg::TakeFeatures f = mocapseg::compute_features(skeleton, motion);
    EXPECT_EQ(f.frames(), 500);
    EXPECT_GE(f.angles.minCoeff(), 0.0) << amc;
    EXPECT_LE(f.angles.maxCoeff(), kPi) << amc;
    EXPECT_GE(f.distances.minCoeff(), 0.0) << amc;
  }
}

TEST(Features, HandBuiltElbows) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton& skeleton = skeleton13();
  const mocapseg::FeatureExtractor extractor(skeleton);
  ASSERT_EQ(mocapseg::kAnglePairs[0].first, "lhumerus");
  ASSERT_EQ(mocapseg::kAnglePairs[0].second, "lradius");
  const int clavicle = bone(skeleton, "lclavicle"), humerus = bone(skeleton, "lhumerus"),
            radius = bone(skeleton, "lradius"), wrist = bone(skeleton, "lwrist");
  ASSERT_EQ(skeleton.bones[static_cast<std::size_t>(humerus)].parent, clavicle);
  ASSERT_EQ(skeleton.bones[static_cast<std::size_t>(radius)].parent, humerus);

  // Every joint at the origin except the left arm: shoulder (clavicle end) at (0, 1, 0), elbow
  // (humerus end) 0.3 m along +x, wrist (radius end) 0.25 m further along +x: a straight arm.
  const auto joints = static_cast<Eigen::Index>(skeleton.bones.size());
  JointPositions positions = JointPositions::Zero(3, joints);
  positions.col(clavicle) = Vector3d(0, 1, 0);
  positions.col(humerus) = Vector3d(0.3, 1, 0);
  positions.col(radius) = Vector3d(0.55, 1, 0);
  positions.col(wrist) = Vector3d(0.55, 1, 0);
  mocapseg::FeatureRow angles, distances;
  extractor.compute(positions, angles, distances);
  EXPECT_NEAR(angles[0], 0.0, 1e-12);
  // Distances from the root (at the origin): lhumerus, lradius ends.
  EXPECT_NEAR(distances[0], std::hypot(0.3, 1.0), 1e-12);
  EXPECT_NEAR(distances[1], std::hypot(0.55, 1.0), 1e-12);

  // Forearm turned down to -z: the upper arm is (0.3, 0, 0), the forearm (0, 0, -0.25).
  positions.col(radius) = Vector3d(0.3, 1, -0.25);
  extractor.compute(positions, angles, distances);
  EXPECT_NEAR(angles[0], kPi / 2, 1e-12);
  EXPECT_NEAR(distances[1], std::sqrt(0.09 + 1 + 0.0625), 1e-12);

  // Folded back on itself: pi.
  positions.col(radius) = Vector3d(0.1, 1, 0);
  extractor.compute(positions, angles, distances);
  EXPECT_NEAR(angles[0], kPi, 1e-12);
  for (int i = 0; i < mocapseg::kFeatureDims; ++i) {
    EXPECT_GE(angles[i], 0.0);
    EXPECT_LE(angles[i], kPi);
    EXPECT_GE(distances[i], 0.0);
  }
}

// The torso twist is the angle between the hip line and the shoulder line, so it is the same for
// a twist to the left and to the right: a pose and its mirror image have the same features, up to
// swapping left and right (what the recurrence detector's mirror relies on).
TEST(Features, TorsoTwistIsTheSameTurnedLeftOrRight) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton& skeleton = skeleton13();
  const mocapseg::FeatureExtractor extractor(skeleton);
  constexpr int kTwist = 11;
  ASSERT_TRUE(mocapseg::kAnglePairs[kTwist].across);
  const int left_hip = bone(skeleton, "lhipjoint"), right_hip = bone(skeleton, "rhipjoint"),
            left_shoulder = bone(skeleton, "lclavicle"),
            right_shoulder = bone(skeleton, "rclavicle");
  const auto twist_of = [&](double turn) {
    // Hips 0.1 m either side of the root along x (left at +x); shoulders 0.2 m either side of
    // the neck, 0.5 m up, turned by `turn` about the vertical y.
    const auto joints = static_cast<Eigen::Index>(skeleton.bones.size());
    JointPositions positions = JointPositions::Zero(3, joints);
    positions.col(left_hip) = Vector3d(0.1, 0, 0);
    positions.col(right_hip) = Vector3d(-0.1, 0, 0);
    positions.col(left_shoulder) = Vector3d(0.2 * std::cos(turn), 0.5, 0.2 * std::sin(turn));
    positions.col(right_shoulder) = -positions.col(left_shoulder) + Vector3d(0, 1, 0);
    mocapseg::FeatureRow angles, distances;
    extractor.compute(positions, angles, distances);
    return angles[kTwist];
  };
  EXPECT_NEAR(twist_of(0.0), 0.0, 1e-12);
  EXPECT_NEAR(twist_of(0.4), 0.4, 1e-12);
  EXPECT_NEAR(twist_of(-0.4), 0.4, 1e-12);
}

TEST(Features, ElbowThroughKinematics) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton& skeleton = skeleton13();
  const Kinematics kinematics(skeleton);
  const mocapseg::FeatureExtractor extractor(skeleton);
  JointPositions positions(3, kinematics.joints());
  mocapseg::FeatureRow angles, distances;
  const auto channel = [&](std::string_view name) {
    return static_cast<std::size_t>(skeleton.bones[static_cast<std::size_t>(bone(skeleton, name))]
                                        .first_channel);
  };

  // Rest pose (all dofs zero): the CMU arm is straight (humerus and radius both along +x).
  std::vector<double> channels(static_cast<std::size_t>(skeleton.channels), 0.0);
  kinematics.pose(channels.data(), positions);
  extractor.compute(positions, angles, distances);
  EXPECT_NEAR(angles[0], 0.0, 1e-9);
  EXPECT_NEAR(angles[1], 0.0, 1e-9);

  // Any shoulder rotation with lradius rx = 0 keeps the arm straight: the radius shares the
  // humerus's axis and direction, so its world rotation equals the humerus's.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> degrees(-90.0, 90.0);
  for (int trial = 0; trial < 20; ++trial) {
    for (std::size_t k = 0; k < 3; ++k) channels[channel("lhumerus") + k] = degrees(rng);
    for (std::size_t k = 3; k < 6; ++k) channels[k] = degrees(rng);  // root rotation too
    kinematics.pose(channels.data(), positions);
    extractor.compute(positions, angles, distances);
    EXPECT_NEAR(angles[0], 0.0, 1e-9);
  }

  // lradius rx = 90 bends the elbow by a right angle: lradius's axis is C = Rz(-90) Ry(-30)
  // Rx(180), so rx turns about C x = (0, -cos 30, sin 30), which is perpendicular to the bone's
  // rest direction (1, 0, 0). rx = 45 bends it by pi/4.
  channels[channel("lradius")] = 90;
  kinematics.pose(channels.data(), positions);
  extractor.compute(positions, angles, distances);
  EXPECT_NEAR(angles[0], kPi / 2, 1e-9);
  channels[channel("lradius")] = 45;
  kinematics.pose(channels.data(), positions);
  extractor.compute(positions, angles, distances);
  EXPECT_NEAR(angles[0], kPi / 4, 1e-9);
}

TEST(Features, SkeletonWithoutFeatureBonesThrows) {
  const Skeleton skeleton = mocapseg::parse_asf(kTinyAsf, "tiny.asf");
  EXPECT_THROW(mocapseg::FeatureExtractor{skeleton}, std::out_of_range);
}

}  // namespace
