// Tests of the Acclaim ASF/AMC reader: the real CMU takes, and malformed inputs built by
// mutating those files in memory or written by hand.
#include "mocapseg/acclaim.hpp"

#include <gtest/gtest.h>

#include "data_paths.hpp"

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace {

using mocapseg::Motion;
using mocapseg::ParseError;
using mocapseg::Skeleton;

const std::filesystem::path& cmu_dir() {
  static const std::filesystem::path dir = std::filesystem::path(MOCAPSEG_DATA_DIR) / "cmu";
  return dir;
}


/// Contents of a CMU file, read once per test program.
const std::string& cmu_text(const std::string& name) {
  static std::map<std::string, std::string> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    std::ifstream in(cmu_dir() / name, std::ios::binary);
    if (!in) throw std::runtime_error("cannot open " + (cmu_dir() / name).string());
    std::ostringstream contents;
    contents << in.rdbuf();
    it = cache.emplace(name, contents.str()).first;
  }
  return it->second;
}

const Skeleton& cmu_skeleton(const std::string& name) {
  static std::map<std::string, Skeleton> cache;
  auto it = cache.find(name);
  if (it == cache.end()) it = cache.emplace(name, mocapseg::parse_asf(cmu_text(name), name)).first;
  return it->second;
}

/// 1-based number of the line holding byte `position`.
int line_at(std::string_view text, std::size_t position) {
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() +
                                                        static_cast<std::ptrdiff_t>(position),
                                         '\n'));
}

/// Position of `needle` at or after `from`; a missing needle is a broken fixture.
std::size_t find(std::string_view text, std::string_view needle, std::size_t from = 0) {
  const std::size_t position = text.find(needle, from);
  if (position == std::string_view::npos)
    throw std::logic_error("fixture text lacks '" + std::string(needle) + "'");
  return position;
}

/// Start of the first line whose text begins with `prefix`, at or after `from`.
std::size_t line_start(std::string_view text, std::string_view prefix, std::size_t from = 0) {
  if (from == 0 && text.substr(0, prefix.size()) == prefix) return 0;
  std::string needle(1, '\n');
  needle.append(prefix);
  return find(text, needle, from == 0 ? 0 : from - 1) + 1;
}

/// Replaces the content of the line starting at `start` (its line end is kept).
std::string replace_line(std::string text, std::size_t start, std::string_view content) {
  std::size_t end = text.find('\n', start);
  if (end == std::string::npos) end = text.size();
  if (end > start && text[end - 1] == '\r') --end;
  text.replace(start, end - start, content);
  return text;
}

/// The content of the line starting at `start`, without its line end.
std::string line_text(std::string_view text, std::size_t start) {
  std::size_t end = text.find('\n', start);
  if (end == std::string_view::npos) end = text.size();
  if (end > start && text[end - 1] == '\r') --end;
  return std::string(text.substr(start, end - start));
}

std::string to_lf(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i)
    if (!(text[i] == '\r' && i + 1 < text.size() && text[i + 1] == '\n')) out += text[i];
  return out;
}

bool starts_with(std::string_view text, std::string_view prefix) {
  return text.substr(0, prefix.size()) == prefix;
}

/// Runs `parse`, which must throw a ParseError at `line` whose message holds `fragment` and
/// whose what() begins with "source:line:".
template <typename Parse>
::testing::AssertionResult fails_with(Parse&& parse, const std::string& source, int line,
                                      const std::string& fragment) {
  try {
    parse();
  } catch (const ParseError& error) {
    const std::string what = error.what();
    // Line 0 (nothing read: an empty file) is left out of the message.
    const std::string prefix = source + (line > 0 ? ":" + std::to_string(line) : "") + ":";
    if (error.line() != line)
      return ::testing::AssertionFailure()
             << "line " << error.line() << ", expected " << line << ": " << what;
    if (error.file() != source)
      return ::testing::AssertionFailure() << "file '" << error.file() << "': " << what;
    if (!starts_with(what, prefix))
      return ::testing::AssertionFailure() << "what() does not start with '" << prefix
                                           << "': " << what;
    if (what.find(fragment) == std::string::npos)
      return ::testing::AssertionFailure() << "message lacks '" << fragment << "': " << what;
    return ::testing::AssertionSuccess();
  } catch (const std::exception& error) {
    return ::testing::AssertionFailure() << "not a ParseError: " << error.what();
  }
  return ::testing::AssertionFailure() << "no exception; expected '" << fragment << "'";
}

::testing::AssertionResult asf_fails(const std::string& text, int line,
                                     const std::string& fragment) {
  return fails_with([&] { (void)mocapseg::parse_asf(text, "test.asf"); }, "test.asf", line,
                    fragment);
}

::testing::AssertionResult amc_fails(const std::string& text, const Skeleton& skeleton, int line,
                                     const std::string& fragment) {
  return fails_with([&] { (void)mocapseg::parse_amc(text, skeleton, "test.amc"); }, "test.amc",
                    line, fragment);
}

// A hand-written skeleton: root + 'hip' (no dofs) + 'thigh' (rx ry rz) + 'shin' (rx).
constexpr std::string_view kSmallAsf =
    "# a small skeleton\n"
    ":version 1.10\n"                  // 2
    ":name small\n"                    // 3
    ":units\n"                         // 4
    "  mass 1.0\n"                     // 5
    "  length 0.45\n"                  // 6
    "  angle deg\n"                    // 7
    ":documentation\n"                 // 8
    "  free text: begin end 1 2 3\n"   // 9
    ":root\n"                          // 10
    "  order TX TY TZ RX RY RZ\n"      // 11
    "  axis XYZ\n"                     // 12
    "  position 0 0 0\n"               // 13
    "  orientation 0 0 0\n"            // 14
    ":bonedata\n"                      // 15
    "  begin\n"                        // 16
    "    id 1\n"                       // 17
    "    name hip\n"                   // 18
    "    direction 0 -1 0\n"           // 19
    "    length 1\n"                   // 20
    "    axis 0 0 0 XYZ\n"             // 21
    "  end\n"                          // 22
    "  begin\n"                        // 23
    "    id 2\n"                       // 24
    "    name thigh\n"                 // 25
    "    direction 0 -1 0\n"           // 26
    "    length 10\n"                  // 27
    "    axis 0 0 20 XYZ\n"            // 28
    "    dof rx ry rz\n"               // 29
    "    limits (-160.0 20.0)\n"       // 30
    "           (-70.0 70.0)\n"        // 31
    "           (-60.0 70.0)\n"        // 32
    "  end\n"                          // 33
    "  begin\n"                        // 34
    "    id 3\n"                       // 35
    "    name shin\n"                  // 36
    "    direction 0 -1 0\n"           // 37
    "    length 12\n"                  // 38
    "    axis 0 0 20 XYZ\n"            // 39
    "    dof rx\n"                     // 40
    "  end\n"                          // 41
    ":hierarchy\n"                     // 42
    "  begin\n"                        // 43
    "    root hip\n"                   // 44
    "    hip thigh\n"                  // 45
    "    thigh shin\n"                 // 46
    "  end\n";                         // 47

constexpr std::string_view kSmallAmc =
    "# a small motion\n"
    ":FULLY-SPECIFIED\n"                // 2
    ":DEGREES\n"                        // 3
    "1\n"                               // 4
    "root 1 2 3 4 5 6\n"                // 5
    "thigh 10 20 30\n"                  // 6
    "shin 40\n"                         // 7
    "2\n"                               // 8
    "shin 41\n"                         // 9  (bone order within a frame is free)
    "root 1.5 2.5 3.5 -4 -5 -6\n"       // 10
    "thigh 11 21 31\n"                  // 11
    "3\n"                               // 12
    "root 0 0 0 0 0 0\n"                // 13
    "thigh -1e-3 2.5E+1 -0.5\n"         // 14
    "shin 42\n";                        // 15

const Skeleton& small_skeleton() {
  static const Skeleton skeleton = mocapseg::parse_asf(kSmallAsf, "small.asf");
  return skeleton;
}

/// The text with the line `line` (1-based) replaced.
std::string with_line(std::string_view text, int line, std::string_view content) {
  std::size_t start = 0;
  for (int i = 1; i < line; ++i) start = text.find('\n', start) + 1;
  return replace_line(std::string(text), start, content);
}

// ---------------------------------------------------------------------------------------------
// Valid input.

TEST(AcclaimReader, SmallHandWrittenFilesParse) {
  const Skeleton& skeleton = small_skeleton();
  EXPECT_EQ(skeleton.name, "small");
  ASSERT_EQ(skeleton.bones.size(), 4u);
  EXPECT_EQ(skeleton.channels, 10);
  EXPECT_EQ(skeleton.bones[0].name, "root");
  EXPECT_EQ(skeleton.index_of("thigh"), 2);
  EXPECT_EQ(skeleton.bones[2].parent, 1);
  EXPECT_EQ(skeleton.bones[2].first_channel, 6);
  EXPECT_EQ(skeleton.bones[3].first_channel, 9);
  EXPECT_NEAR(skeleton.bones[3].offset.y(), -12 * 0.0254 / 0.45, 1e-15);
  EXPECT_THROW((void)skeleton.index_of("tail"), std::out_of_range);

  const Motion motion = mocapseg::parse_amc(kSmallAmc, skeleton, "small.amc");
  ASSERT_EQ(motion.frames(), 3);
  ASSERT_EQ(motion.channels.cols(), 10);
  EXPECT_TRUE(motion.warnings.empty());
  const double frame2[] = {1.5, 2.5, 3.5, -4, -5, -6, 11, 21, 31, 41};
  for (int c = 0; c < 10; ++c) EXPECT_EQ(motion.channels(1, c), frame2[c]) << "channel " << c;
  EXPECT_EQ(motion.channels(2, 6), -1e-3);
  EXPECT_EQ(motion.channels(2, 7), 25.0);
}

TEST(AcclaimReader, RealFilesParse) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const struct {
    const char* asf;
    const char* amc;
    int frames;
  } takes[] = {{"13.asf", "13_30.amc", 2465}, {"14.asf", "14_14.amc", 4653},
               {"86.asf", "86_01.amc", 4579}};
  for (const auto& take : takes) {
    SCOPED_TRACE(take.amc);
    const Skeleton& skeleton = cmu_skeleton(take.asf);
    EXPECT_EQ(skeleton.bones.size(), 31u);
    EXPECT_EQ(skeleton.channels, 62);
    EXPECT_NEAR(skeleton.metres_per_unit, 0.0254 / 0.45, 1e-15);
    for (std::size_t i = 1; i < skeleton.bones.size(); ++i)
      EXPECT_LT(skeleton.bones[i].parent, static_cast<int>(i)) << skeleton.bones[i].name;
    const Motion motion = mocapseg::parse_amc(cmu_text(take.amc), skeleton, take.amc);
    EXPECT_EQ(motion.frames(), take.frames);
    EXPECT_EQ(motion.channels.cols(), 62);
    EXPECT_TRUE(motion.warnings.empty());
  }
  // Spot values of 13_30, frame 1: "root 0.189936 16.3812 -2.54321 -10.9896 -6.1819 1.98305"
  // and "lfemur -8.54418 -6.22509 -7.10811".
  const Skeleton& skeleton = cmu_skeleton("13.asf");
  const Motion motion = mocapseg::parse_amc(cmu_text("13_30.amc"), skeleton, "13_30.amc", 1);
  EXPECT_EQ(motion.channels(0, 0), 0.189936);
  EXPECT_EQ(motion.channels(0, 5), 1.98305);
  const int lfemur = skeleton.bones[static_cast<std::size_t>(skeleton.index_of("lfemur"))]
                         .first_channel;
  EXPECT_EQ(motion.channels(0, lfemur), -8.54418);
  EXPECT_EQ(motion.channels(0, lfemur + 2), -7.10811);
}

TEST(AcclaimReader, CrlfAndLfGiveIdenticalResults) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string& asf = cmu_text("13.asf");
  const std::string& amc = cmu_text("13_30.amc");
  ASSERT_NE(asf.find("\r\n"), std::string::npos);
  ASSERT_NE(amc.find("\r\n"), std::string::npos);
  const std::string asf_lf = to_lf(asf), amc_lf = to_lf(amc);
  ASSERT_EQ(asf_lf.find('\r'), std::string::npos);

  const Skeleton crlf = mocapseg::parse_asf(asf, "13.asf");
  const Skeleton lf = mocapseg::parse_asf(asf_lf, "13.asf");
  EXPECT_EQ(crlf.name, lf.name);
  EXPECT_EQ(crlf.channels, lf.channels);
  EXPECT_EQ(crlf.root_position, lf.root_position);
  ASSERT_EQ(crlf.bones.size(), lf.bones.size());
  for (std::size_t i = 0; i < crlf.bones.size(); ++i) {
    SCOPED_TRACE(crlf.bones[i].name);
    EXPECT_EQ(crlf.bones[i].name, lf.bones[i].name);
    EXPECT_EQ(crlf.bones[i].parent, lf.bones[i].parent);
    EXPECT_EQ(crlf.bones[i].offset, lf.bones[i].offset);
    EXPECT_EQ(crlf.bones[i].axis, lf.bones[i].axis);
    EXPECT_EQ(crlf.bones[i].dofs, lf.bones[i].dofs);
    EXPECT_EQ(crlf.bones[i].first_channel, lf.bones[i].first_channel);
  }
  const Motion motion_crlf = mocapseg::parse_amc(amc, crlf, "13_30.amc");
  const Motion motion_lf = mocapseg::parse_amc(amc_lf, lf, "13_30.amc");
  EXPECT_EQ(motion_crlf.frames(), 2465);
  EXPECT_TRUE(motion_crlf.channels == motion_lf.channels);

  // Errors name the same line either way.
  const std::size_t at = line_start(amc, "lfemur ", line_start(amc, "700\r"));
  const std::size_t at_lf = line_start(amc_lf, "lfemur ", line_start(amc_lf, "700\n"));
  const int line = line_at(amc, at);
  ASSERT_EQ(line, line_at(amc_lf, at_lf));
  EXPECT_TRUE(amc_fails(replace_line(amc, at, "lfemur 1 2"), crlf, line, "got 2"));
  EXPECT_TRUE(amc_fails(replace_line(amc_lf, at_lf, "lfemur 1 2"), lf, line, "got 2"));
}

// ---------------------------------------------------------------------------------------------
// Empty, garbage and binary input.

TEST(AcclaimReader, EmptyFiles) {
  EXPECT_TRUE(asf_fails("", 0, "expected a ':root' section"));
  EXPECT_TRUE(asf_fails("\n\n# only a comment\n", 3, "expected a ':root' section"));
  EXPECT_TRUE(amc_fails("", small_skeleton(), 0, "expected at least one frame"));
  EXPECT_TRUE(amc_fails(":FULLY-SPECIFIED\r\n:DEGREES\r\n", small_skeleton(), 2,
                        "expected at least one frame"));
}

TEST(AcclaimReader, GarbageAndBinary) {
  // A PNG header: the first line's first token is not a section keyword.
  const std::string png("\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\x01\0", 20);
  EXPECT_TRUE(asf_fails(png, 1, "expected a ':section' keyword"));
  EXPECT_TRUE(amc_fails(png, small_skeleton(), 1, "expected a frame number"));

  // Random bytes without a newline, starting with a byte that is neither space, '#' nor ':'.
  std::mt19937 rng(1234);
  std::string noise(3000, '\0');
  for (char& c : noise) c = static_cast<char>(rng() & 0xff);
  std::replace(noise.begin(), noise.end(), '\n', 'x');
  noise[0] = '\x7f';
  EXPECT_TRUE(asf_fails(noise, 1, "expected a ':section' keyword"));
  EXPECT_TRUE(amc_fails(noise, small_skeleton(), 1, "expected a frame number"));

  // A NUL byte inside a number is not a number.
  std::string nul_value(kSmallAmc);
  nul_value[find(nul_value, "thigh 10") + 7] = '\0';
  EXPECT_TRUE(amc_fails(nul_value, small_skeleton(), 6, "expected a finite number for 'thigh'"));
}

TEST(AcclaimReader, RandomBytesOnlyEverThrowParseError) {
  // Random bytes and random splices of valid tokens: whatever the parsers make of them, the
  // only failure is a ParseError whose what() agrees with its line().
  const std::vector<std::string_view> words = {
      ":root", ":bonedata", ":hierarchy", ":units", "begin", "end", "name", "thigh", "root",
      "dof",   "rx",        "axis",       "XYZ",    "1",     "-2.5", "nan", "\n",   "\r\n",
      " ",     "order",     "TX",         "length", "0",     "shin", "direction", "#"};
  std::mt19937 rng(99);
  for (int trial = 0; trial < 400; ++trial) {
    std::string text;
    const auto size = rng() % 300;
    for (unsigned i = 0; i < size; ++i) {
      if (trial % 2 == 0) text += static_cast<char>(rng() & 0xff);
      else (text += words[rng() % words.size()]) += (rng() % 3 == 0 ? "\n" : " ");
    }
    for (int which = 0; which < 2; ++which) {
      try {
        if (which == 0) (void)mocapseg::parse_asf(text, "r");
        else (void)mocapseg::parse_amc(text, small_skeleton(), "r");
      } catch (const ParseError& error) {
        EXPECT_TRUE(starts_with(error.what(), "r:" + std::to_string(error.line()) + ":"))
            << error.what();
        EXPECT_GE(error.line(), 0);
        EXPECT_LE(error.line(), 1 + static_cast<int>(std::count(text.begin(), text.end(), '\n')));
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// ASF errors.

TEST(AcclaimReader, TruncatedAsfInBonedata) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string& asf = cmu_text("13.asf");
  const std::size_t name = line_start(asf, "     name ltibia");
  const std::size_t begin = asf.rfind("  begin", name);
  const std::size_t length = line_start(asf, "     length", name);
  // Cut after a whole line: the bone never ends; the error names its 'begin' line.
  const std::string after_length = asf.substr(0, asf.find('\n', length) + 1);
  EXPECT_TRUE(asf_fails(after_length, line_at(asf, begin), "bone has no 'end' before end of file"));
  // Cut in the middle of the direction vector: the line itself is short.
  const std::size_t direction = line_start(asf, "     direction", name);
  const std::string mid_direction = asf.substr(0, find(asf, "-0.9", direction) + 4);
  EXPECT_TRUE(asf_fails(mid_direction, line_at(asf, direction),
                        "expected a number after 'direction', got end of line"));
  // Cut right after ':bonedata': no bones and no hierarchy; the root alone is a valid (if
  // useless) skeleton.
  const std::string bonedata_only = asf.substr(0, find(asf, ":bonedata") + 11);
  EXPECT_EQ(mocapseg::parse_asf(bonedata_only, "t").bones.size(), 1u);
  // Cut before ':bonedata'.
  const std::string no_bonedata = asf.substr(0, find(asf, ":bonedata"));
  EXPECT_TRUE(asf_fails(no_bonedata, line_at(asf, find(asf, ":bonedata")) - 1,
                        "expected a ':bonedata' section"));
}

TEST(AcclaimReader, TruncatedAsfInHierarchy) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string& asf = cmu_text("13.asf");
  const std::size_t line = line_start(asf, "    lfemur ltibia");
  // After a whole line: 'end' is missing.
  const std::string whole = asf.substr(0, asf.find('\n', line) + 1);
  EXPECT_TRUE(asf_fails(whole, line_at(asf, line), "expected 'end' of ':hierarchy'"));
  // In the middle of a bone name.
  const std::string mid_name = asf.substr(0, line + std::string_view("    lfemur lti").size());
  EXPECT_TRUE(asf_fails(mid_name, line_at(asf, line), "hierarchy names unknown bone 'lti'"));
  // Just after ':hierarchy'.
  const std::string header = asf.substr(0, find(asf, ":hierarchy") + 12);
  EXPECT_TRUE(asf_fails(header, line_at(asf, find(asf, ":hierarchy")),
                        "expected 'end' of ':hierarchy' before end of file"));
  // Just before ':hierarchy': every bone lacks a parent; the error names the first bone's
  // 'begin' line.
  const std::string no_hierarchy = asf.substr(0, find(asf, ":hierarchy"));
  EXPECT_TRUE(asf_fails(no_hierarchy, line_at(asf, find(asf, "  begin")),
                        "bone 'lhipjoint' is not in the ':hierarchy'"));
}

TEST(AcclaimReader, AsfNonFiniteNumbers) {
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 26, "    direction 0 nan 0"), 26,
                        "expected a finite number, got 'nan'"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 27, "    length inf"), 27,
                        "expected a finite number, got 'inf'"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 28, "    axis 0 0 -infinity XYZ"), 28,
                        "expected a finite number, got '-infinity'"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 13, "  position 0 1e999 0"), 13,
                        "expected a finite number, got '1e999'"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 6, "  length 0"), 6, "positive 'length'"));
}

TEST(AcclaimReader, UnknownDofToken) {
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 29, "    dof rx ry rq"), 29,
                        "expected a dof (rx ry rz tx ty tz l), got 'rq'"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 11, "  order TX TY TQ RX RY RZ"), 11,
                        "expected a root channel (TX TY TZ RX RY RZ), got 'TQ'"));
  // Dof names are case-insensitive, as CMU's root 'order' line shows.
  EXPECT_EQ(mocapseg::parse_asf(with_line(kSmallAsf, 29, "    dof RX ry Rz"), "t").channels, 10);
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string& asf = cmu_text("13.asf");
  const std::size_t dof = line_start(asf, "    dof rx ry rz");
  EXPECT_TRUE(asf_fails(replace_line(asf, dof, "    dof rx ry rzz"), line_at(asf, dof),
                        "got 'rzz'"));
}

TEST(AcclaimReader, OtherAsfErrors) {
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 28, "    axis 0 0 20 XYY"), 28,
                        "expected 'axis <x> <y> <z> <order>'"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 12, "  axis XY"), 12, "root axis order"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 7, "  angle grad"), 7, "'angle deg' or"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 25, "    name hip"), 23,
                        "bone 'hip' is defined twice"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 36, "    name"), 36, "expected a bone name"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 36, "    colour red"), 36,
                        "expected a bone field"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 34, "  bgein"), 34, "expected 'begin' of a bone"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 2, "version 1.10"), 2,
                        "expected a ':section' keyword, got 'version'"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 14, "  rotation 0 0 0"), 14,
                        "expected order, axis, position or orientation"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 43, "    root hip"), 43, "expected 'begin'"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 46, "    thigh shin hip"), 46,
                        "bone 'hip' has two parents"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 46, "    thigh shin root"), 46,
                        "'root'"));  // the root is nobody's child
}

TEST(AcclaimReader, HierarchyUnknownBone) {
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 46, "    thigh shinn"), 46,
                        "hierarchy names unknown bone 'shinn'"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 46, "    thihg shin"), 46,
                        "hierarchy names unknown bone 'thihg'"));
  // A bone left out of the hierarchy: the error names the bone's 'begin' line.
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 46, "    thigh"), 34,
                        "bone 'shin' is not in the ':hierarchy'"));
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string& asf = cmu_text("13.asf");
  const std::size_t line = line_start(asf, "    lfemur ltibia");
  EXPECT_TRUE(asf_fails(replace_line(asf, line, "    lfemur ltibai"), line_at(asf, line),
                        "hierarchy names unknown bone 'ltibai'"));
}

// Regression: a cycle used to be reported at the last line of the file (wherever ':hierarchy'
// happened to end), and a bone missing from the hierarchy likewise, because both are detected
// after parsing, when the line counter sits at the end. They now name the hierarchy line that
// closes the cycle and the bone's 'begin' line.
TEST(AcclaimReader, HierarchyCycle) {
  // hip -> thigh -> shin -> hip, the root's only child missing. Line 47 closes the cycle.
  std::string cycle = with_line(kSmallAsf, 44, "    root");
  cycle = with_line(cycle, 47, "    shin hip\n  end\n# trailing comment");
  EXPECT_TRUE(asf_fails(cycle, 47, "':hierarchy' has a cycle through bone 'hip'"));
  // A bone that is its own parent.
  std::string self = with_line(kSmallAsf, 46, "    shin shin");
  EXPECT_TRUE(asf_fails(self, 46, "':hierarchy' has a cycle through bone 'shin'"));
  // A two-bone cycle beside a valid bone ('hip'); line 46 closes it.
  std::string two = with_line(kSmallAsf, 45, "    shin thigh");
  EXPECT_TRUE(asf_fails(two, 46, "':hierarchy' has a cycle through bone 'shin'"));
}

// Regression: a channel listed twice ('dof rx rx rx', 'order TX TX TZ ...') was read as two
// columns of a frame for one rotation, each applied in turn.
TEST(AcclaimReader, AChannelListedTwiceIsRefused) {
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 29, "    dof rx rx rx"), 29,
                        "expected each channel once, got 'rx' twice"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 29, "    dof rx ry RX"), 29, "got 'RX' twice"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 11, "  order TX TX TZ RX RY RZ"), 11,
                        "expected each channel once, got 'TX' twice"));
}

// Regression: a negative 'length' turned the bone backwards, and a finite but huge one (1e300,
// or a tiny ':units length') passed the reader and made the features NaN.
TEST(AcclaimReader, ABoneLengthBelowZeroOrOverAKilometreIsRefused) {
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 27, "    length -5"), 27,
                        "expected a bone 'length' of 0 or more, got -5"));
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 27, "    length 1e300"), 27,
                        "expected a bone 'length' of at most 1000 m, got 1e300"));
  // At ':units length 0.45' a kilometre is 17716.5 units.
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 27, "    length 17717"), 27, "(1000.03 m)"));
  const Skeleton longest = mocapseg::parse_asf(with_line(kSmallAsf, 27, "    length 17716"), "t");
  EXPECT_NEAR(longest.bones[2].offset.norm(), 17716 * 0.0254 / 0.45, 1e-9);
  // A unit that makes every bone huge is caught at the first bone's length.
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 6, "  length 1e-300"), 20, "at most 1000 m"));
  // A bone of no length only rotates.
  const Skeleton none = mocapseg::parse_asf(with_line(kSmallAsf, 27, "    length 0"), "t");
  EXPECT_TRUE(none.bones[2].offset.isZero(0));
}

// Regression: 'direction 0 0 0' cannot be scaled to length 1 and left the bone without an offset;
// so did components of 1e200, whose squared norm overflowed, and of 1e-200, whose underflowed.
TEST(AcclaimReader, ADirectionIsScaledToLengthOneOrRefusedWhenZero) {
  EXPECT_TRUE(asf_fails(with_line(kSmallAsf, 26, "    direction 0 0 0"), 26,
                        "bone 'thigh' has a 'length' but no 'direction' that is not zero"));
  // A bone of length 0 only rotates: it may point nowhere.
  const std::string still = with_line(with_line(kSmallAsf, 26, "    direction 0 0 0"), 27,
                                      "    length 0");
  EXPECT_EQ(mocapseg::parse_asf(still, "t").bones[2].offset, Eigen::Vector3d::Zero());
  const Eigen::Vector3d thigh = small_skeleton().bones[2].offset;
  for (const char* line : {"    direction 0 -1e200 0", "    direction 0 -1e-200 0"}) {
    SCOPED_TRACE(line);
    const Skeleton skeleton = mocapseg::parse_asf(with_line(kSmallAsf, 26, line), "t");
    EXPECT_NEAR((skeleton.bones[2].offset - thigh).norm(), 0, 1e-15);
  }
}

// Regression: two bones run together (the first's 'end' and the second's 'begin' lost) became one
// bone named after the second, with the dofs of both.
TEST(AcclaimReader, ASecondNameInOneBoneIsRefused) {
  const std::string joined = with_line(with_line(kSmallAsf, 33, ""), 34, "");
  EXPECT_TRUE(asf_fails(joined, 36,
                        "expected 'end' of bone 'thigh' before another 'name', got 'name shin'"));
}

// ---------------------------------------------------------------------------------------------
// AMC errors.

TEST(AcclaimReader, AmcBoneNotInSkeleton) {
  EXPECT_TRUE(amc_fails(with_line(kSmallAmc, 11, "tail 11 21 31"), small_skeleton(), 11,
                        "bone 'tail' is not in the skeleton small.asf"));
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string& amc = cmu_text("13_30.amc");
  const Skeleton& skeleton = cmu_skeleton("13.asf");
  const std::size_t at = line_start(amc, "rthumb ", line_start(amc, "500\r"));
  EXPECT_TRUE(amc_fails(replace_line(amc, at, "rpinky -17 -20"), skeleton, line_at(amc, at),
                        "bone 'rpinky' is not in the skeleton 13.asf"));
  // The same take against a skeleton that lacks one of its bones (renamed in the ASF).
  std::string asf = cmu_text("13.asf");
  for (std::size_t p = asf.find("rthumb"); p != std::string::npos; p = asf.find("rthumb", p))
    asf.replace(p, 6, "rpinky");
  const Skeleton renamed = mocapseg::parse_asf(asf, "renamed.asf");
  const std::size_t first = line_start(amc, "rthumb ");
  EXPECT_TRUE(amc_fails(amc, renamed, line_at(amc, first),
                        "bone 'rthumb' is not in the skeleton renamed.asf"));
}

TEST(AcclaimReader, AmcWrongValueCount) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string& amc = cmu_text("13_30.amc");
  const Skeleton& skeleton = cmu_skeleton("13.asf");
  const std::size_t at = line_start(amc, "lfemur ", line_start(amc, "1000\r"));
  const int line = line_at(amc, at);
  const std::string original = line_text(amc, at);
  const std::string two = original.substr(0, original.rfind(' '));
  EXPECT_TRUE(fails_with([&] { (void)mocapseg::parse_amc(replace_line(amc, at, two), skeleton,
                                                         "13_30.amc"); },
                         "13_30.amc", line, "expected 3 values for 'lfemur', got 2"));
  EXPECT_TRUE(amc_fails(replace_line(amc, at, original + " 7"), skeleton, line,
                        "expected 3 values for 'lfemur', got 4"));
  EXPECT_TRUE(amc_fails(replace_line(amc, at, "lfemur"), skeleton, line,
                        "expected 3 values for 'lfemur', got 0"));
  EXPECT_TRUE(amc_fails(with_line(kSmallAmc, 9, "shin"), small_skeleton(), 9,
                        "expected 1 values for 'shin', got 0"));
  EXPECT_TRUE(amc_fails(with_line(kSmallAmc, 5, "root 1 2 3 4 5 6 7"), small_skeleton(), 5,
                        "expected 6 values for 'root', got 7"));
}

TEST(AcclaimReader, AmcNonFiniteValues) {
  for (const char* bad : {"nan", "NaN", "-nan", "inf", "-inf", "infinity", "1e400"}) {
    SCOPED_TRACE(bad);
    const std::string text = with_line(kSmallAmc, 11, std::string("thigh 11 ") + bad + " 31");
    EXPECT_TRUE(amc_fails(text, small_skeleton(), 11,
                          "expected a finite number for 'thigh' value 2, got '" +
                              std::string(bad) + "'"));
  }
  EXPECT_TRUE(amc_fails(with_line(kSmallAmc, 14, "thigh 1 2 3x"), small_skeleton(), 14,
                        "value 3, got '3x'"));
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string& amc = cmu_text("13_30.amc");
  const std::size_t at = line_start(amc, "root ", line_start(amc, "1200\r"));
  EXPECT_TRUE(amc_fails(replace_line(amc, at, "root 0 16 -2 nan -6 1"), cmu_skeleton("13.asf"),
                        line_at(amc, at), "for 'root' value 4, got 'nan'"));
}

TEST(AcclaimReader, AmcFrameNumbers) {
  EXPECT_TRUE(amc_fails(with_line(kSmallAmc, 8, "3"), small_skeleton(), 8,
                        "expected frame number 2, got 3"));
  EXPECT_TRUE(amc_fails(with_line(kSmallAmc, 12, "2"), small_skeleton(), 12,
                        "expected frame number 3, got 2"));
  EXPECT_TRUE(amc_fails(with_line(kSmallAmc, 8, "2 3"), small_skeleton(), 8,
                        "expected frame number 2, got '2 3'"));
  EXPECT_TRUE(amc_fails(with_line(kSmallAmc, 4, "one"), small_skeleton(), 4,
                        "expected a frame number, got 'one'"));
  // Numbering may start anywhere; it must then count up by one.
  const std::string from_seven =
      with_line(with_line(with_line(kSmallAmc, 4, "7"), 8, "8"), 12, "9");
  EXPECT_EQ(mocapseg::parse_amc(from_seven, small_skeleton(), "t").frames(), 3);
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string& amc = cmu_text("13_30.amc");
  const std::size_t at = line_start(amc, "1000\r");
  EXPECT_TRUE(amc_fails(replace_line(amc, at, "1001"), cmu_skeleton("13.asf"), line_at(amc, at),
                        "expected frame number 1000, got 1001"));
}

// Regression: the expected frame number was an int incremented after every frame, so a frame
// numbered INT_MAX overflowed it (signed overflow: UB, which UBSan reports). It is now 64-bit.
TEST(AcclaimReader, AmcHugeFrameNumbers) {
  const std::string big = with_line(kSmallAmc, 4, "2147483647");
  const std::string one_frame = big.substr(0, big.find("\n2\n") + 1);
  const Motion motion = mocapseg::parse_amc(one_frame, small_skeleton(), "t");
  EXPECT_EQ(motion.frames(), 1);
  // The next frame would be 2147483648, which is not an int frame number.
  EXPECT_TRUE(amc_fails(with_line(big, 8, "2147483648"), small_skeleton(), 8,
                        "expected frame number 2147483648"));
  EXPECT_TRUE(amc_fails(big, small_skeleton(), 8, "expected frame number 2147483648, got 2"));
}

TEST(AcclaimReader, AmcMissingAndDuplicateBones) {
  // Frame 2 lacks 'thigh': the next frame number arrives first.
  const std::string missing = with_line(kSmallAmc, 11, "");
  EXPECT_TRUE(amc_fails(missing, small_skeleton(), 12,
                        "frame 2 has 2 of 3 bones before the next frame number"));
  EXPECT_TRUE(amc_fails(with_line(kSmallAmc, 11, "shin 1"), small_skeleton(), 11,
                        "bone 'shin' appears twice in frame 2"));
}

// Regression: a bone without dofs (here 'hip') listed in a frame counted as one of the frame's
// bones, so a frame listing it instead of a real bone was accepted and silently kept the
// missing bone's values from the previous frame.
TEST(AcclaimReader, AmcBoneWithoutDofsDoesNotCountTowardsFrame) {
  const std::string text = with_line(kSmallAmc, 11, "hip");
  EXPECT_TRUE(amc_fails(text, small_skeleton(), 12,
                        "frame 2 has 2 of 3 bones before the next frame number"));
  // Listing it in addition to the real bones is harmless.
  const std::string extra = with_line(kSmallAmc, 10, "hip\nroot 1.5 2.5 3.5 -4 -5 -6");
  EXPECT_EQ(mocapseg::parse_amc(extra, small_skeleton(), "t").frames(), 3);
}

// ---------------------------------------------------------------------------------------------
// Truncated last frame, max_frames.

TEST(AcclaimReader, TruncatedLastFrameIsDroppedWithWarning) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const struct {
    const char* asf;
    const char* amc;
    int frames;
  } takes[] = {{"13.asf", "13_30.amc", 2465}, {"14.asf", "14_14.amc", 4653},
               {"86.asf", "86_01.amc", 4579}};
  for (const auto& take : takes) {
    SCOPED_TRACE(take.amc);
    const std::string& amc = cmu_text(take.amc);
    const std::string last = std::to_string(take.frames) + "\r";
    const std::size_t frame = line_start(amc, last);
    // Cut in the middle of the lfemur line (it has 3 values; keep 1 and a half).
    const std::size_t lfemur = line_start(amc, "lfemur ", frame);
    const std::size_t cut = amc.find(' ', lfemur + 8) + 3;
    const Motion motion =
        mocapseg::parse_amc(amc.substr(0, cut), cmu_skeleton(take.asf), take.amc);
    EXPECT_EQ(motion.frames(), take.frames - 1);
    ASSERT_EQ(motion.warnings.size(), 1u);
    const std::string where = std::string(take.amc) + ":" + std::to_string(line_at(amc, frame));
    EXPECT_TRUE(starts_with(motion.warnings[0], where + ":")) << motion.warnings[0];
    EXPECT_NE(motion.warnings[0].find("frame " + std::to_string(take.frames) + " is truncated"),
              std::string::npos)
        << motion.warnings[0];
  }
}

// Regression: a cut inside the last frame's number ("24" of "2465"), inside a bone name
// ("lfe" of "lfemur") or inside a value ("-" of "-13.4", "2.08413e" of "2.08413e-014") was an
// error (wrong frame number, unknown bone, bad number) instead of a truncated frame, because
// only a short value count was recognised as truncation. This sweep cuts the third frame of a
// three-frame prefix of 13_30 at every byte.
TEST(AcclaimReader, TruncationAtEveryByteOfTheLastFrame) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const std::string& full = cmu_text("13_30.amc");
  const Skeleton& skeleton = cmu_skeleton("13.asf");
  const std::string text = full.substr(0, line_start(full, "4\r"));
  const std::size_t frame3 = line_start(text, "3\r");
  const std::size_t last_line = text.rfind('\n', text.size() - 2) + 1;
  const std::size_t first_digit = text.find_first_of("0123456789", last_line);
  const std::string where = "t.amc:" + std::to_string(line_at(text, frame3)) + ":";
  for (std::size_t cut = frame3 + 1; cut < text.size(); ++cut) {
    SCOPED_TRACE("cut at byte " + std::to_string(cut) + " after '" +
                 text.substr(text.rfind('\n', cut - 1) + 1, cut - text.rfind('\n', cut - 1) - 1) +
                 "'");
    Motion motion;
    try {
      motion = mocapseg::parse_amc(std::string_view(text).substr(0, cut), skeleton, "t.amc");
    } catch (const std::exception& error) {
      ADD_FAILURE() << error.what();
      continue;
    }
    if (cut > first_digit) {  // the last line has its one value: the frame is complete
      EXPECT_EQ(motion.frames(), 3);
      EXPECT_TRUE(motion.warnings.empty());
    } else {
      EXPECT_EQ(motion.frames(), 2);
      ASSERT_EQ(motion.warnings.size(), 1u);
      EXPECT_TRUE(starts_with(motion.warnings[0], where)) << motion.warnings[0];
    }
  }
  // A whole number line of the next frame with nothing after it is a truncated frame too.
  const Motion four = mocapseg::parse_amc(text + "4\r\n", skeleton, "t.amc");
  EXPECT_EQ(four.frames(), 3);
  EXPECT_EQ(four.warnings.size(), 1u);
  // But a wrong number, even on the last line, is an error.
  EXPECT_TRUE(amc_fails(text + "5", skeleton, line_at(text, text.size()),
                        "expected frame number 4, got 5"));
  // And so is garbage on the last line.
  EXPECT_TRUE(amc_fails(text.substr(0, last_line) + "ltoes 1.5x", skeleton,
                        line_at(text, last_line), "value 1, got '1.5x'"));
  EXPECT_TRUE(amc_fails(text.substr(0, last_line) + "ltoez", skeleton, line_at(text, last_line),
                        "bone 'ltoez' is not in the skeleton"));
}

TEST(AcclaimReader, TruncatedSmallMotion) {
  // Cut after "thigh -1e-3 2.5E+1 -" on line 14: the last value is incomplete; frame 3 is
  // dropped.
  const std::string_view amc = kSmallAmc;
  const Motion motion = mocapseg::parse_amc(amc.substr(0, amc.find("2.5E+1 -") + 8),
                                            small_skeleton(), "s.amc");
  EXPECT_EQ(motion.frames(), 2);
  ASSERT_EQ(motion.warnings.size(), 1u);
  EXPECT_EQ(motion.warnings[0], "s.amc:12: frame 3 is truncated at the end of the file; dropped");
  // A cut in the only frame leaves no frame at all: that is an error.
  EXPECT_TRUE(amc_fails(std::string(amc.substr(0, amc.find("thigh 10") + 7)), small_skeleton(),
                        6, "expected at least one frame"));
}

// Regression: max_frames was compared with the number of values read so far (frames x
// channels), not with the number of frames, so max_frames = 10 stopped after one frame.
TEST(AcclaimReader, MaxFrames) {
  const Motion two = mocapseg::parse_amc(kSmallAmc, small_skeleton(), "s", 2);
  EXPECT_EQ(two.frames(), 2);
  EXPECT_EQ(two.channels(1, 9), 41.0);
  EXPECT_EQ(mocapseg::parse_amc(kSmallAmc, small_skeleton(), "s", 1).frames(), 1);
  EXPECT_EQ(mocapseg::parse_amc(kSmallAmc, small_skeleton(), "s", 3).frames(), 3);
  EXPECT_EQ(mocapseg::parse_amc(kSmallAmc, small_skeleton(), "s", 50).frames(), 3);
  EXPECT_EQ(mocapseg::parse_amc(kSmallAmc, small_skeleton(), "s", 0).frames(), 3);
  EXPECT_EQ(mocapseg::parse_amc(kSmallAmc, small_skeleton(), "s", -1).frames(), 3);
  // Frames past the limit are not read, so their errors do not matter.
  EXPECT_EQ(mocapseg::parse_amc(with_line(kSmallAmc, 14, "garbage"), small_skeleton(), "s", 2)
                .frames(),
            2);
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton& skeleton = cmu_skeleton("13.asf");
  const std::string& amc = cmu_text("13_30.amc");
  const Motion all = mocapseg::parse_amc(amc, skeleton, "13_30.amc");
  const Motion ten = mocapseg::parse_amc(amc, skeleton, "13_30.amc", 10);
  ASSERT_EQ(ten.frames(), 10);
  EXPECT_TRUE(ten.channels == all.channels.topRows(10));
  EXPECT_EQ(mocapseg::parse_amc(amc, skeleton, "13_30.amc", 5000).frames(), 2465);
}

/// A file under the temp directory holding `content`, removed at the end of its scope.
class TempFile {
 public:
  TempFile(const std::string& name, std::string_view content)
      : path_((std::filesystem::temp_directory_path() /
               ("mocapseg_acclaim_" + std::to_string(std::random_device{}()) + "_" + name))
                  .string()) {
    std::ofstream(path_, std::ios::binary) << content;
  }
  ~TempFile() {
    std::error_code ignored;
    std::filesystem::remove(path_, ignored);
  }
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Regression: the readers slurped a file whole before parsing it, so one without line breaks
// (/dev/zero, a sparse file of zeros) grew memory without bound and never ended. They now read in
// chunks and stop at the first NUL byte or at a line over 1 MiB, naming the file and line.
TEST(AcclaimReader, DevZeroIsRefusedAsBinaryAtItsFirstByte) {
  if (!std::filesystem::exists("/dev/zero")) GTEST_SKIP() << "no /dev/zero";
  EXPECT_TRUE(fails_with([] { (void)mocapseg::read_amc("/dev/zero", small_skeleton()); },
                         "/dev/zero", 1, "expected text, got a NUL byte at column 1"));
  EXPECT_TRUE(
      fails_with([] { (void)mocapseg::read_asf("/dev/zero"); }, "/dev/zero", 1, "NUL byte"));
}

TEST(AcclaimReader, AFileWithANulByteIsRefusedAtItsLineAndColumn) {
  std::string amc(kSmallAmc);
  amc[find(amc, "thigh 10") + 7] = '\0';  // line 6, column 8
  const TempFile file("nul.amc", amc);
  EXPECT_TRUE(fails_with([&] { (void)mocapseg::read_amc(file.path(), small_skeleton()); },
                         file.path(), 6, "expected text, got a NUL byte at column 8"));
}

TEST(AcclaimReader, ALineOverAMebibyteIsRefusedAtItsLine) {
  const std::size_t cap = std::size_t{1} << 20;
  const TempFile longest("longest.asf", with_line(kSmallAsf, 9, std::string(cap, 'x')));
  EXPECT_EQ(mocapseg::read_asf(longest.path()).channels, 10);
  const TempFile longer("longer.asf", with_line(kSmallAsf, 9, std::string(cap + 1, 'x')));
  EXPECT_TRUE(fails_with([&] { (void)mocapseg::read_asf(longer.path()); }, longer.path(), 9,
                         "expected a line of at most 1048576 bytes, got a longer one"));
}

TEST(AcclaimReader, ReadFileErrors) {
  EXPECT_THROW((void)mocapseg::read_asf("/nonexistent/dir/x.asf"), std::runtime_error);
  EXPECT_THROW((void)mocapseg::read_amc("/nonexistent/dir/x.amc", small_skeleton()),
               std::runtime_error);
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton skeleton = mocapseg::read_asf((cmu_dir() / "86.asf").string());
  EXPECT_EQ(skeleton.source, (cmu_dir() / "86.asf").string());
  EXPECT_EQ(mocapseg::read_amc((cmu_dir() / "86_01.amc").string(), skeleton, 7).frames(), 7);
}

}  // namespace

// The AMC writer: what it writes reads back to the same values, to the bit.
namespace {

TEST(AmcWriter, WhatItWritesReadsBackToTheSameValues) {
  const Skeleton& skeleton = small_skeleton();
  const Motion motion = mocapseg::parse_amc(kSmallAmc, skeleton, "small.amc");
  mocapseg::ChannelRows rows = motion.channels;
  // Values whose shortest decimal form is long, tiny or huge must survive too.
  rows(0, 0) = 0.1 + 0.2;
  rows(0, 1) = -1e-300;
  rows(0, 2) = 6.02214076e23;
  rows(1, 9) = 1.0 / 3.0;
  std::ostringstream written;
  mocapseg::write_amc(written, skeleton, rows);
  const Motion back = mocapseg::parse_amc(written.str(), skeleton, "written.amc");
  ASSERT_EQ(back.frames(), rows.rows());
  EXPECT_TRUE(back.warnings.empty());
  for (Eigen::Index f = 0; f < rows.rows(); ++f)
    for (Eigen::Index c = 0; c < rows.cols(); ++c)
      EXPECT_EQ(back.channels(f, c), rows(f, c)) << "frame " << f << ", channel " << c;
}

TEST(AmcWriter, ACutOfAMotionIsNumberedFromOne) {
  const Skeleton& skeleton = small_skeleton();
  const Motion motion = mocapseg::parse_amc(kSmallAmc, skeleton, "small.amc");
  std::ostringstream written;
  mocapseg::write_amc(written, skeleton, motion.channels.middleRows(1, 2));
  const std::string text = written.str();
  EXPECT_TRUE(text.starts_with("#!OML:ASF small.asf\n:FULLY-SPECIFIED\n:DEGREES\n1\n")) << text;
  EXPECT_NE(text.find("\n2\n"), std::string::npos);
  EXPECT_EQ(text.find("\n3\n"), std::string::npos);
  const Motion back = mocapseg::parse_amc(text, skeleton, "written.amc");
  ASSERT_EQ(back.frames(), 2);
  EXPECT_EQ(back.channels.row(0), motion.channels.row(1));
}

TEST(AmcWriter, RowsOfAnotherSkeletonAreRefused) {
  const Skeleton& skeleton = small_skeleton();
  std::ostringstream written;
  EXPECT_THROW(mocapseg::write_amc(written, skeleton, mocapseg::ChannelRows::Zero(2, 9)),
               std::invalid_argument);
}

TEST(AmcWriter, ARealTakeReadsBackUnchanged) {
  MOCAPSEG_REQUIRE_SHARED_DATA();
  const Skeleton& skeleton = cmu_skeleton("86.asf");
  const Motion motion = mocapseg::parse_amc(cmu_text("86_01.amc"), skeleton, "86_01.amc");
  std::ostringstream written;
  mocapseg::write_amc(written, skeleton, motion.channels);
  const Motion back = mocapseg::parse_amc(written.str(), skeleton, "written.amc");
  EXPECT_TRUE(back.channels == motion.channels);
}

}  // namespace
