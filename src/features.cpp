#include "mocapseg/features.hpp"

#include <algorithm>
#include <cmath>

namespace mocapseg {

FeatureExtractor::FeatureExtractor(const Skeleton& skeleton) {
  const auto ends = [&](std::string_view name) {
    const int bone = skeleton.index_of(name);
    return BoneEnds{skeleton.bones[static_cast<std::size_t>(bone)].parent, bone};
  };
  for (std::size_t i = 0; i < kFeatureDims; ++i) {
    first_[i] = ends(kAnglePairs[i].first);
    second_[i] = ends(kAnglePairs[i].second);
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
  return features;
}

}  // namespace mocapseg
