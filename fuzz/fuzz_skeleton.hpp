// The small skeleton the AMC fuzzer (and the corpus regression test) parses motions against:
// bones with 0, 1, 2, 3 and 4 channels, translations and a stretch dof, so every branch of the
// AMC reader and of forward kinematics is reachable from a short input.
#pragma once

#include <string_view>

#include "mocapseg/acclaim.hpp"

namespace mocapseg::fuzz {

inline constexpr std::string_view kFuzzAsf =
    ":version 1.10\n"
    ":name fuzz\n"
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
    "    name hip\n"
    "    direction 0.6 -0.8 0\n"
    "    length 2.5\n"
    "    axis 0 0 0 XYZ\n"
    "  end\n"
    "  begin\n"
    "    id 2\n"
    "    name femur\n"
    "    direction 0.34202 -0.939693 0\n"
    "    length 7.6\n"
    "    axis 0 0 20 XYZ\n"
    "    dof rx ry rz\n"
    "  end\n"
    "  begin\n"
    "    id 3\n"
    "    name tibia\n"
    "    direction 0.34202 -0.939693 0\n"
    "    length 8.1\n"
    "    axis 0 0 20 XYZ\n"
    "    dof rx\n"
    "  end\n"
    "  begin\n"
    "    id 4\n"
    "    name foot\n"
    "    direction 0 0 1\n"
    "    length 2.2\n"
    "    axis -90 7 0 XZY\n"
    "    dof rx rz\n"
    "  end\n"
    "  begin\n"
    "    id 5\n"
    "    name spine\n"
    "    direction 0 1 0\n"
    "    length 2\n"
    "    axis 0 0 0 ZYX\n"
    "    dof tx ty l rz\n"
    "  end\n"
    ":hierarchy\n"
    "  begin\n"
    "    root hip spine\n"
    "    hip femur\n"
    "    femur tibia\n"
    "    tibia foot\n"
    "  end\n";

/// The skeleton of kFuzzAsf, parsed once.
inline const Skeleton& fuzz_skeleton() {
  static const Skeleton skeleton = parse_asf(kFuzzAsf, "fuzz.asf");
  return skeleton;
}

}  // namespace mocapseg::fuzz
