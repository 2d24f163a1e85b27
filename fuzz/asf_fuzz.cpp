// libFuzzer target: parse_asf on arbitrary bytes. A ParseError (or any std::exception) is an
// acceptable answer; a crash, hang, sanitizer report or a skeleton that breaks the reader's
// documented invariants is not. A skeleton that parses is also posed once.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <string_view>
#include <vector>

#include "mocapseg/acclaim.hpp"
#include "mocapseg/kinematics.hpp"

namespace {

void require(bool condition) {
  if (!condition) std::abort();  // reported by libFuzzer as a crash, with the input saved
}

void check(const mocapseg::Skeleton& skeleton) {
  require(!skeleton.bones.empty() && skeleton.bones[0].name == "root");
  require(skeleton.bones[0].parent == -1);
  int channel = 0;
  for (std::size_t i = 0; i < skeleton.bones.size(); ++i) {
    const mocapseg::Bone& bone = skeleton.bones[i];
    if (i > 0) require(bone.parent >= 0 && bone.parent < static_cast<int>(i));
    require(skeleton.find(bone.name) == static_cast<int>(i));
    require(bone.first_channel == channel);
    channel += static_cast<int>(bone.dofs.size());
  }
  require(skeleton.channels == channel);
  require(std::isfinite(skeleton.metres_per_unit) && skeleton.metres_per_unit > 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const mocapseg::Skeleton skeleton = mocapseg::parse_asf(text, "fuzz.asf");
    check(skeleton);
    const mocapseg::Kinematics kinematics(skeleton);
    const std::vector<double> channels(static_cast<std::size_t>(skeleton.channels), 1.0);
    mocapseg::JointPositions positions(3, kinematics.joints());
    kinematics.pose(channels.data(), positions);
  } catch (const std::exception&) {
    // ParseError, std::runtime_error, std::out_of_range, ...: a rejected input.
  }
  return 0;
}
