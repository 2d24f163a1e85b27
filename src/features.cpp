#include "mocapseg/features.hpp"

#include <algorithm>
#include <cmath>

namespace mocapseg {

std::string other_side(std::string_view bone) {
  std::string name(bone);
  if (!name.empty() && (name[0] == 'l' || name[0] == 'r')) name[0] = name[0] == 'l' ? 'r' : 'l';
  return name;
}

std::array<int, 2 * kFeatureDims> mirror_permutation() {
  std::array<int, 2 * kFeatureDims> permutation{};
  for (std::size_t i = 0; i < kFeatureDims; ++i) {
    permutation[i] = static_cast<int>(i);
    permutation[kFeatureDims + i] = static_cast<int>(kFeatureDims + i);
    for (std::size_t j = 0; j < kFeatureDims; ++j) {
      if (other_side(kAnglePairs[i].first) == kAnglePairs[j].first &&
          other_side(kAnglePairs[i].second) == kAnglePairs[j].second)
        permutation[i] = static_cast<int>(j);
      if (other_side(kDistanceBones[i]) == kDistanceBones[j])
        permutation[kFeatureDims + i] = static_cast<int>(kFeatureDims + j);
    }
  }
  return permutation;
}

FeatureExtractor::FeatureExtractor(const Skeleton& skeleton) {
  const auto ends = [&](std::string_view name, bool across) {
    const int bone = skeleton.index_of(name);
    return BoneEnds{across ? skeleton.index_of(other_side(name))
                           : skeleton.bones[static_cast<std::size_t>(bone)].parent,
                    bone};
  };
  for (std::size_t i = 0; i < kFeatureDims; ++i) {
    first_[i] = ends(kAnglePairs[i].first, kAnglePairs[i].across);
    second_[i] = ends(kAnglePairs[i].second, kAnglePairs[i].across);
    distance_joint_[i] = skeleton.index_of(kDistanceBones[i]);
  }
}

void FeatureExtractor::compute(const JointPositions& positions, FeatureRow& angles,
                               FeatureRow& distances) const noexcept {
  const auto vector_of = [&](BoneEnds bone) -> Eigen::Vector3d {
    return positions.col(bone.distal) - positions.col(bone.proximal);
  };
  for (int i = 0; i < kFeatureDims; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Eigen::Vector3d a = vector_of(first_[k]);
    const Eigen::Vector3d b = vector_of(second_[k]);
    // atan2 of |a x b| and a.b is eq. (1)'s angle, but accurate near 0 and pi where acos is not.
    angles[i] = std::atan2(a.cross(b).norm(), a.dot(b));
    distances[i] = (positions.col(distance_joint_[k]) - positions.col(0)).norm();
  }
}

Eigen::MatrixXd poses_of(const TakeFeatures& features) {
  Eigen::MatrixXd poses(features.frames(), 2 * kFeatureDims);
  poses << features.angles, features.distances;
  return poses;
}

Eigen::MatrixXd compute_rotations(const Skeleton& skeleton, const Motion& motion) {
  std::array<const Bone*, kRotationBones.size()> bones{};
  for (std::size_t j = 0; j < bones.size(); ++j)
    bones[j] = &skeleton.bones[static_cast<std::size_t>(skeleton.index_of(kRotationBones[j]))];
  Eigen::MatrixXd rotations(motion.frames(), kRotationDims);
  for (int frame = 0; frame < motion.frames(); ++frame) {
    const double* channels = motion.channels.row(frame).data();
    for (int j = 0; j < static_cast<int>(bones.size()); ++j) {
      const Bone& bone = *bones[static_cast<std::size_t>(j)];
      const Eigen::Quaterniond q(
          bone.axis *
          dof_rotation(bone.dofs, channels + bone.first_channel, skeleton.radians_per_unit) *
          bone.axis.transpose());
      const Eigen::RowVector4d value(q.w(), q.x(), q.y(), q.z());
      const bool flip = frame == 0 ? value[0] < 0
                                   : value.dot(rotations.block<1, 4>(frame - 1, 4 * j)) < 0;
      rotations.block<1, 4>(frame, 4 * j) = flip ? -value : value;
    }
  }
  return rotations;
}

TakeFeatures compute_features(const Skeleton& skeleton, const Motion& motion) {
  const Kinematics kinematics(skeleton);
  const FeatureExtractor extractor(skeleton);
  TakeFeatures features;
  features.angles.resize(motion.frames(), kFeatureDims);
  features.distances.resize(motion.frames(), kFeatureDims);
  JointPositions positions(3, kinematics.joints());
  FeatureRow angles, distances;
  for (int frame = 0; frame < motion.frames(); ++frame) {
    kinematics.pose(motion.channels.row(frame).data(), positions);
    extractor.compute(positions, angles, distances);
    features.angles.row(frame) = angles;
    features.distances.row(frame) = distances;
  }
  const auto has = [&](std::string_view bone) { return skeleton.find(bone) >= 0; };
  if (std::all_of(kRotationBones.begin(), kRotationBones.end(), has))
    features.rotations = compute_rotations(skeleton, motion);
  return features;
}

}  // namespace mocapseg
