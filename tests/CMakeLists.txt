find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB mocapseg_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(mocapseg_tests ${mocapseg_test_sources})
target_link_libraries(mocapseg_tests PRIVATE mocapseg::core mocapseg::replay mocapseg::sinks mocapseg::drivers mocapseg::runtime GTest::gtest GTest::gtest_main)
target_compile_definitions(mocapseg_tests PRIVATE
  MOCAPSEG_DATA_DIR="${MOCAPSEG_DATA_DIR}"
  MOCAPSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MOCAPSEG_CLI="$<TARGET_FILE:mocapseg>")
add_dependencies(mocapseg_tests mocapseg)
mocapseg_warnings(mocapseg_tests)
gtest_discover_tests(mocapseg_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The live view end to end: `mocapseg replay --view` on 13_30 in Debian's headless Chromium via
# chromedriver (standard-library Python, no npm). Exit 77 (skipped) without chromium,
# chromium-driver or the shared data, unless MOCAPSEG_E2E_REQUIRED=1 makes that a failure.
# MOCAPSEG_SCREENSHOT=<path> keeps the screenshot (docs/figures/live-view.png).
find_program(MOCAPSEG_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)  # Debian's, not a pyenv
find_program(MOCAPSEG_PYTHON3 python3)
if(MOCAPSEG_PYTHON3)
  add_test(NAME live_view_e2e COMMAND ${MOCAPSEG_PYTHON3}
    ${CMAKE_CURRENT_SOURCE_DIR}/e2e/live_view_e2e.py --cli $<TARGET_FILE:mocapseg>
    --data ${MOCAPSEG_DATA_DIR})
  set_tests_properties(live_view_e2e PROPERTIES LABELS "e2e" SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()

# The USB driver against a device umockdev emulates for the real libusb (sysfs, /dev, udev and
# usbfs ioctls through its preload library, which the binary re-executes itself under). A
# separate executable: the preload library must be there from the process's start.
find_package(PkgConfig REQUIRED)
pkg_check_modules(UMOCKDEV REQUIRED IMPORTED_TARGET umockdev-1.0)
add_executable(mocapseg_usb_emulated_tests usb_emulated/usb_source_emulated_test.cpp)
target_link_libraries(mocapseg_usb_emulated_tests PRIVATE mocapseg::drivers PkgConfig::UMOCKDEV
  GTest::gtest)
target_compile_definitions(mocapseg_usb_emulated_tests PRIVATE
  MOCAPSEG_DATA_DIR="${MOCAPSEG_DATA_DIR}"
  MOCAPSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MOCAPSEG_CLI="$<TARGET_FILE:mocapseg>")
add_dependencies(mocapseg_usb_emulated_tests mocapseg)
mocapseg_warnings(mocapseg_usb_emulated_tests)
gtest_discover_tests(mocapseg_usb_emulated_tests DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300 LABELS "usb;threaded")
