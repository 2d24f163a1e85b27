// Where tests find the shared CMU data; tests that need it skip with a message when it is absent.
#pragma once

#include <filesystem>
#include <string>

namespace mocapseg::testing {

inline std::string data_path(const std::string& relative) {
  return std::string(MOCAPSEG_DATA_DIR) + "/" + relative;
}

inline bool have_shared_data() {
  return std::filesystem::exists(data_path("cmu/13_30.amc"));
}

#define MOCAPSEG_REQUIRE_SHARED_DATA()                                                    \
  do {                                                                                    \
    if (!::mocapseg::testing::have_shared_data())                                         \
      GTEST_SKIP() << "shared CMU data not found at " MOCAPSEG_DATA_DIR " (../shared/data)"; \
  } while (false)

struct SharedTake {
  std::string subject;
  std::string take;
};

inline const SharedTake kSharedTakes[] = {{"13", "13_30"}, {"14", "14_14"}, {"86", "86_01"}};

}  // namespace mocapseg::testing
