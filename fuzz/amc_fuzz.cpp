// libFuzzer target: parse_amc on arbitrary bytes against a small fixed skeleton (parsed once
// from the ASF text in fuzz_skeleton.hpp). A ParseError (or any std::exception) is an acceptable
// answer; a crash, hang, sanitizer report or a motion that breaks the reader's documented
// invariants is not. Frames that parse are posed by forward kinematics.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <string_view>

#include "fuzz_skeleton.hpp"
#include "mocapseg/acclaim.hpp"
#include "mocapseg/kinematics.hpp"

namespace {

void require(bool condition) {
  if (!condition) std::abort();  // reported by libFuzzer as a crash, with the input saved
}

void check(const mocapseg::Motion& motion, const mocapseg::Skeleton& skeleton, int max_frames) {
  require(motion.frames() >= 1);
  if (max_frames > 0) require(motion.frames() <= max_frames);
  require(motion.channels.cols() == skeleton.channels);
  require(motion.channels.allFinite());  // NaN and infinities are rejected
  require(motion.warnings.size() <= 1);  // only a truncated last frame warns
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const mocapseg::Skeleton& skeleton = mocapseg::fuzz::fuzz_skeleton();
  static const mocapseg::Kinematics kinematics(skeleton);
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  // Unlimited, then a limit of 1 to 3 frames chosen by the input, so both paths are exercised.
  const int limits[] = {0, 1 + static_cast<int>(size % 3)};
  for (const int max_frames : limits) {
    try {
      const mocapseg::Motion motion = mocapseg::parse_amc(text, skeleton, "fuzz.amc", max_frames);
      check(motion, skeleton, max_frames);
      mocapseg::JointPositions positions(3, kinematics.joints());
      for (int frame = 0; frame < motion.frames() && frame < 64; ++frame)
        kinematics.pose(motion.channels.row(frame).data(), positions);
    } catch (const std::exception&) {
      // ParseError, std::runtime_error, std::out_of_range, ...: a rejected input.
    }
  }
  return 0;
}
