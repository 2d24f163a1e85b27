// Writing numbers for the motion writers (AMC, BVH): the shortest decimal form that reads back to
// the same double, so a file written from values read holds those very values.
#pragma once

#include <array>
#include <charconv>
#include <ostream>
#include <string_view>

namespace mocapseg {

inline void write_shortest(std::ostream& out, double value) {
  std::array<char, 32> text{};  // the longest double, "-2.2250738585072014e-308", fits
  char* first = text.data();
  const char* last = std::to_chars(first, first + text.size(), value).ptr;
  out << std::string_view(first, static_cast<std::size_t>(last - first));
}

}  // namespace mocapseg
