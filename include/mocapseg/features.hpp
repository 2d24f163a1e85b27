// The paper's two feature sets per frame (section 2.2): 12 angles between bone pairs (eq. 1) and
// 12 distances from the root to bone ends (Table 1).
#pragma once

#include <Eigen/Dense>
#include <array>
#include <string_view>

#include "mocapseg/acclaim.hpp"
#include "mocapseg/kinematics.hpp"

namespace mocapseg {

inline constexpr int kFeatureDims = 12;

/// Rows are frames, columns the 12 features of one set.
using FeatureMatrix = Eigen::Matrix<double, Eigen::Dynamic, kFeatureDims, Eigen::RowMajor>;
using FeatureRow = Eigen::Matrix<double, 1, kFeatureDims>;

struct BonePair {
  std::string_view first;
  std::string_view second;
  std::string_view meaning;
};

/// The 12 angle features. The paper's figure listing them is missing; these are the joints that
/// carry whole-body behaviour (decision, METHOD.md 1): each angle is between the two bones'
/// vectors (proximal end to distal end), in [0, pi].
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
    {"lhipjoint", "lclavicle", "torso twist (pelvis vs shoulder girdle)"},
}};

/// Table 1: distance from the root to the distal end of each bone (decision, METHOD.md 1: a bone
/// is a segment; its distal end is the point that moves with the limb).
inline constexpr std::array<std::string_view, kFeatureDims> kDistanceBones = {
    "lhumerus", "lradius", "lwrist", "rhumerus", "rradius", "rwrist",
    "lfemur",   "ltibia",  "lfoot",  "rfemur",   "rtibia",  "rfoot"};

/// Resolves the tables against one skeleton, then computes both feature rows of a pose without
/// allocating. Throws std::out_of_range when the skeleton lacks a named bone.
class FeatureExtractor {
 public:
  explicit FeatureExtractor(const Skeleton& skeleton);

  void compute(const JointPositions& positions, FeatureRow& angles,
               FeatureRow& distances) const noexcept;

 private:
  struct BoneEnds {
    int proximal;  // parent's column
    int distal;    // the bone's own column
  };
  std::array<BoneEnds, kFeatureDims> first_{}, second_{};
  std::array<int, kFeatureDims> distance_joint_{};
};

/// Both feature sets of a whole take.
struct TakeFeatures {
  FeatureMatrix angles;
  FeatureMatrix distances;
  [[nodiscard]] int frames() const { return static_cast<int>(angles.rows()); }
};

[[nodiscard]] TakeFeatures compute_features(const Skeleton& skeleton, const Motion& motion);

}  // namespace mocapseg
