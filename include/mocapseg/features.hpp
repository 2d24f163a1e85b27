// The paper's two feature sets per frame (section 2.2): 12 angles between bone pairs (eq. 1) and
// 12 distances from the root to bone ends (Table 1).
#pragma once

#include <Eigen/Dense>
#include <array>
#include <string>
#include <string_view>

#include "mocapseg/acclaim.hpp"
#include "mocapseg/kinematics.hpp"

namespace mocapseg {

inline constexpr int kFeatureDims = 12;

/// Rows are frames, columns the 12 features of one set.
using FeatureMatrix = Eigen::Matrix<double, Eigen::Dynamic, kFeatureDims, Eigen::RowMajor>;
using FeatureRow = Eigen::Matrix<double, 1, kFeatureDims>;
/// One set's features as a column, and a matrix over them (a covariance, eigenvectors).
using Vector12 = Eigen::Matrix<double, kFeatureDims, 1>;
using Matrix12 = Eigen::Matrix<double, kFeatureDims, kFeatureDims>;

struct BonePair {
  std::string_view first;
  std::string_view second;
  std::string_view meaning;
  /// Each vector runs across the body, from the other side's counterpart of the bone to the
  /// bone (end to end), instead of along the bone: a line through both hips or both shoulders.
  bool across = false;
};

/// The 12 angle features. The paper's figure listing them is missing; these are the joints that
/// carry whole-body behaviour (decision, METHOD.md 1): each angle is between the two bones'
/// vectors (proximal end to distal end), in [0, pi]. The torso twist is the one angle between
/// lines across the body, the hip line and the shoulder line: it is the same for a twist to the
/// left and to the right, as every other feature is for a pose and its mirror image (each has a
/// left and a right counterpart, or lies on the body's midline). Until 2026-12-18 it was the
/// angle between the left hip and left clavicle bones, which a twist to the left opens and one
/// to the right closes: a left-right mirrored behaviour (14_14's twist turns both ways) then
/// read as a different one.
inline constexpr std::array<BonePair, kFeatureDims> kAnglePairs = {{
    {"lhumerus", "lradius", "left elbow flexion"},
    {"rhumerus", "rradius", "right elbow flexion"},
    {"lclavicle", "lhumerus", "left shoulder elevation"},
    {"rclavicle", "rhumerus", "right shoulder elevation"},
    {"lfemur", "ltibia", "left knee flexion"},
    {"rfemur", "rtibia", "right knee flexion"},
    {"lhipjoint", "lfemur", "left hip flexion/abduction"},
    {"rhipjoint", "rfemur", "right hip flexion/abduction"},
    {"ltibia", "lfoot", "left ankle"},
    {"rtibia", "rfoot", "right ankle"},
    {"lowerback", "upperneck", "spine flexion (pelvis to neck)"},
    {"lhipjoint", "lclavicle", "torso twist (hip line vs shoulder line)", true},
}};

/// Table 1: distance from the root to the distal end of each bone (decision, METHOD.md 1: a bone
/// is a segment; its distal end is the point that moves with the limb).
inline constexpr std::array<std::string_view, kFeatureDims> kDistanceBones = {
    "lhumerus", "lradius", "lwrist", "rhumerus", "rradius", "rwrist",
    "lfemur",   "ltibia",  "lfoot",  "rfemur",   "rtibia",  "rfoot"};

/// Barbic et al. 2004 represent a frame as its joint rotations, each a unit quaternion: D = 4J
/// (barbic.hpp names our source). J = 14, so D = 56, is as we recall the paper (unverified), and
/// the root's position and orientation stay out: where the body is and which way it faces is not
/// the behaviour. Which 14 is our decision: the spine and the four limbs down to the feet, the
/// bones that move most; hands, fingers, toes, the neck and the clavicles (constant in some CMU
/// takes) move little.
inline constexpr std::array<std::string_view, 14> kRotationBones = {
    "lowerback", "upperback", "thorax",  "lowerneck", "lhumerus", "lradius", "rhumerus",
    "rradius",   "lfemur",    "ltibia",  "lfoot",     "rfemur",   "rtibia",  "rfoot"};
inline constexpr int kRotationDims = 4 * static_cast<int>(kRotationBones.size());

/// The name with its side letter swapped: a limb bone's counterpart on the other side of the body
/// ("lhumerus" -> "rhumerus" and back). A midline name becomes no bone's name ("lowerback" ->
/// "rowerback"), so a feature on the midline finds no mirror counterpart: it is its own.
[[nodiscard]] std::string other_side(std::string_view bone);

/// Where each of the 24 pose dimensions (the 12 angles, then the 12 distances) goes in the
/// left-right mirrored pose, read off the feature tables' bone names (so it follows them if they
/// change): a feature with no counterpart on the other side (the spine's flexion, the torso twist
/// between the hip and shoulder lines) is its own mirror.
[[nodiscard]] std::array<int, 2 * kFeatureDims> mirror_permutation();

/// Resolves the tables against one skeleton, then computes both feature rows of a pose without
/// allocating. Throws std::out_of_range when the skeleton lacks a named bone.
class FeatureExtractor {
 public:
  explicit FeatureExtractor(const Skeleton& skeleton);

  void compute(const JointPositions& positions, FeatureRow& angles,
               FeatureRow& distances) const noexcept;

 private:
  struct BoneEnds {
    int proximal;  // parent's column (across: the other side's bone)
    int distal;    // the bone's own column
  };
  std::array<BoneEnds, kFeatureDims> first_{}, second_{};
  std::array<int, kFeatureDims> distance_joint_{};
};

/// Both feature sets of a whole take.
struct TakeFeatures {
  FeatureMatrix angles;
  FeatureMatrix distances;
  /// frames x kRotationDims: Barbic et al.'s pose vectors, for the PCA/PPCA baselines (see
  /// compute_rotations). Empty when the skeleton lacks one of kRotationBones (the BVH mappings
  /// have no upperback, and carry rotations on other bones) or the caller builds features
  /// without them (streaming).
  Eigen::MatrixXd rotations;
  [[nodiscard]] int frames() const { return static_cast<int>(angles.rows()); }
};

/// Per frame, each kRotationBones bone's rotation relative to its parent (Acclaim's C M C^-1) as
/// a unit quaternion (w, x, y, z). q and -q are one rotation: each frame keeps the sign nearer the
/// previous frame's (the first frame's has w >= 0), so a bone's path through R^4 has no jumps
/// that PCA would read as motion. Throws std::out_of_range when the skeleton lacks a bone.
[[nodiscard]] Eigen::MatrixXd compute_rotations(const Skeleton& skeleton, const Motion& motion);

/// Both feature sets side by side, a frame a row (angles in radians, then distances in metres):
/// the pose the scale-free detectors compare.
[[nodiscard]] Eigen::MatrixXd poses_of(const TakeFeatures& features);

/// Angles, distances and (when the skeleton has every kRotationBones bone) rotations of every
/// frame.
[[nodiscard]] TakeFeatures compute_features(const Skeleton& skeleton, const Motion& motion);

}  // namespace mocapseg
