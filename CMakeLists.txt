cmake_minimum_required(VERSION 3.25)
project(mocapseg VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Tests and benchmarks default on only when mocapseg is the top-level project.
set(mocapseg_top_level OFF)
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(mocapseg_top_level ON)
endif()
option(MOCAPSEG_BUILD_TESTS "Build the GoogleTest suite" ${mocapseg_top_level})
option(MOCAPSEG_BUILD_BENCH "Build the Google Benchmark programs" ${mocapseg_top_level})
option(MOCAPSEG_WERROR "Treat warnings as errors (on in CI)" OFF)
option(MOCAPSEG_FUZZ "Build libFuzzer targets (needs clang)" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(Threads REQUIRED)

function(mocapseg_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wconversion -Wshadow)
  # GCC 12 reports -Wrestrict on std::string's operator+ inlined at -O2/-O3 (GCC bug 105329): a
  # false positive inside libstdc++ that -Werror would turn into a broken build.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
  if(MOCAPSEG_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# The core library: every source compiled once, linked by the CLI, tests and benchmarks.
file(GLOB mocapseg_core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(mocapseg_core STATIC ${mocapseg_core_sources})
add_library(mocapseg::core ALIAS mocapseg_core)
target_include_directories(mocapseg_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mocapseg_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
mocapseg_warnings(mocapseg_core)
add_subdirectory(replay)
add_subdirectory(sinks)
add_subdirectory(runtime)
add_subdirectory(drivers)

file(GLOB mocapseg_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/mocapseg/*.cpp)
add_executable(mocapseg ${mocapseg_cli_sources})
target_link_libraries(mocapseg PRIVATE mocapseg::core mocapseg::replay mocapseg::sinks mocapseg::runtime
  mocapseg::drivers  CLI11::CLI11)
mocapseg_warnings(mocapseg)

# Where the shared CMU data lives (tests skip when it is absent).
set(MOCAPSEG_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH "Shared CMU data folder")

if(MOCAPSEG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MOCAPSEG_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(MOCAPSEG_FUZZ)
  add_subdirectory(fuzz)
endif()
