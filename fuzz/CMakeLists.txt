# libFuzzer targets for the Acclaim reader (-DMOCAPSEG_FUZZ=ON, a separate build directory
# configured with CC=clang CXX=clang++; scripts/fuzz.sh does all of it). The reader sources are
# compiled straight into each target so they carry the sanitizer instrumentation, which
# mocapseg_core (built without it) would not.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MOCAPSEG_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++")
endif()

set(mocapseg_fuzz_sanitizers -fsanitize=fuzzer,address,undefined)
set(mocapseg_fuzz_reader_sources
  ${mocapseg_SOURCE_DIR}/src/acclaim.cpp
  ${mocapseg_SOURCE_DIR}/src/kinematics.cpp)

foreach(target asf_fuzz amc_fuzz)
  add_executable(${target}
    ${CMAKE_CURRENT_SOURCE_DIR}/${target}.cpp ${mocapseg_fuzz_reader_sources})
  target_include_directories(${target} PRIVATE
    ${mocapseg_SOURCE_DIR}/include ${mocapseg_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE Eigen3::Eigen)
  # -UNDEBUG keeps Eigen's and the reader's asserts on; any UB report aborts the run.
  target_compile_options(${target} PRIVATE ${mocapseg_fuzz_sanitizers}
    -fno-sanitize-recover=all -fno-omit-frame-pointer -g -UNDEBUG)
  target_link_options(${target} PRIVATE ${mocapseg_fuzz_sanitizers})
  mocapseg_warnings(${target})
endforeach()
