find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB mocapseg_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(mocapseg_tests ${mocapseg_test_sources})
target_link_libraries(mocapseg_tests PRIVATE mocapseg::core mocapseg::replay mocapseg::sinks mocapseg::drivers GTest::gtest GTest::gtest_main)
target_compile_definitions(mocapseg_tests PRIVATE
  MOCAPSEG_DATA_DIR="${MOCAPSEG_DATA_DIR}"
  MOCAPSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MOCAPSEG_CLI="$<TARGET_FILE:mocapseg>")
add_dependencies(mocapseg_tests mocapseg)
mocapseg_warnings(mocapseg_tests)
gtest_discover_tests(mocapseg_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
