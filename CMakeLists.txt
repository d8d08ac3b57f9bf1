cmake_minimum_required(VERSION 3.25)
project(vprbench VERSION 0.1.0 DESCRIPTION "Visual place recognition benchmark harness (SegVLAD parity)" LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(VPRBENCH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VPRBENCH_BUILD_TESTS "Build the GoogleTest suite" ON)
option(VPRBENCH_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(VPRBENCH_WITH_FAISS "Use faiss (libfaiss-dev) in benchmarks and as an optional index" ON)
# libFuzzer targets in fuzz/ (clang only; `make fuzz` configures build-fuzz/ with clang-14 and this option).
option(VPRBENCH_FUZZ "Build the libFuzzer targets (clang, ASan + UBSan)" OFF)

add_compile_options(-Wall -Wextra)
if(VPRBENCH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

if(VPRBENCH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VPRBENCH_FUZZ needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  # Every library is instrumented for coverage; the fuzz programs link libFuzzer's main (fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

include(cmake/Dependencies.cmake)
include(cmake/VprbenchHelpers.cmake)

# Where the tests find the project's own test data and the shared fixtures.
set(VPRBENCH_TEST_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/tests/data")
set(VPRBENCH_SHARED_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared")

add_subdirectory(src)
add_subdirectory(harness)
add_subdirectory(fuzz)

if(VPRBENCH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(VPRBENCH_BUILD_BENCH)
  add_subdirectory(bench)
endif()
