// Regression test for the fuzz seed corpus: every file in fuzz/corpus/{asf,amc} goes through
// the parsers (AMC files against the fuzzers' skeleton). Rejecting an input with an exception
// derived from std::exception is fine; anything else escaping is a failure, and seeds whose
// name starts with "valid" must parse.
#include <gtest/gtest.h>

#include <algorithm>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../fuzz/fuzz_skeleton.hpp"
#include "mocapseg/acclaim.hpp"
#include "mocapseg/kinematics.hpp"

namespace {

namespace fs = std::filesystem;

std::vector<fs::path> corpus(const char* kind) {
  std::vector<fs::path> files;
  const fs::path dir = fs::path(MOCAPSEG_SOURCE_DIR) / "fuzz" / "corpus" / kind;
  if (!fs::is_directory(dir)) return files;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir))
    if (entry.is_regular_file()) files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  return files;
}

std::string contents(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

bool must_parse(const fs::path& path) { return path.filename().string().starts_with("valid"); }

template <typename Parse>
void feed(const fs::path& path, Parse&& parse) {
  SCOPED_TRACE(path.string());
  try {
    parse(contents(path));
  } catch (const std::exception& error) {
    EXPECT_FALSE(must_parse(path)) << "a 'valid' seed was rejected: " << error.what();
  } catch (...) {
    ADD_FAILURE() << "an exception not derived from std::exception escaped";
  }
}

TEST(FuzzCorpus, AsfSeeds) {
  const std::vector<fs::path> files = corpus("asf");
  ASSERT_GE(files.size(), 3u) << "fuzz/corpus/asf is missing or nearly empty";
  for (const fs::path& path : files)
    feed(path, [&](const std::string& text) {
      const mocapseg::Skeleton skeleton = mocapseg::parse_asf(text, path.string());
      const mocapseg::Kinematics kinematics(skeleton);
      const std::vector<double> channels(static_cast<std::size_t>(skeleton.channels), 1.0);
      mocapseg::JointPositions positions(3, kinematics.joints());
      kinematics.pose(channels.data(), positions);
      EXPECT_TRUE(positions.allFinite());
    });
}

TEST(FuzzCorpus, AmcSeeds) {
  const std::vector<fs::path> files = corpus("amc");
  ASSERT_GE(files.size(), 3u) << "fuzz/corpus/amc is missing or nearly empty";
  const mocapseg::Skeleton& skeleton = mocapseg::fuzz::fuzz_skeleton();
  for (const fs::path& path : files)
    for (const int max_frames : {0, 1, 2})
      feed(path, [&](const std::string& text) {
        const mocapseg::Motion motion =
            mocapseg::parse_amc(text, skeleton, path.string(), max_frames);
        EXPECT_GE(motion.frames(), 1);
        if (max_frames > 0) {
          EXPECT_LE(motion.frames(), max_frames);
        }
        EXPECT_TRUE(motion.channels.allFinite());
      });
}

}  // namespace
