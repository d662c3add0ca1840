cmake_minimum_required(VERSION 3.16)
project(mdevio VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(MDEVIO_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MDEVIO_BUILD_BENCHMARKS "Build the Google Benchmark microbenchmarks" ON)
option(MDEVIO_BUILD_EXAMPLES "Build the example programs" ON)
# Sanitizer build (CI): "thread" or "address,undefined"; empty = none. MDEVIO_NO_SANITIZE: checks
# to leave out of those (-fno-sanitize=..., after them on the command line so that it counts).
set(MDEVIO_SANITIZE "" CACHE STRING "Sanitizers to build with (-fsanitize=...)")
set(MDEVIO_NO_SANITIZE "" CACHE STRING "Checks left out of MDEVIO_SANITIZE (-fno-sanitize=...)")
if(MDEVIO_SANITIZE)
  # Debug info comes from the build type (the sanitizer scripts choose it).
  add_compile_options(-fsanitize=${MDEVIO_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${MDEVIO_SANITIZE})
  if(MDEVIO_NO_SANITIZE)
    add_compile_options(-fno-sanitize=${MDEVIO_NO_SANITIZE})
  endif()
endif()
# libFuzzer targets tests/fuzz/fuzz_* (clang only; scripts/run_fuzz.sh): the parsers they fuzz
# get libFuzzer's coverage instrumentation (tests/fuzz/CMakeLists.txt), the fuzz executables link
# its main; the rest of the build (estimator, factors) is not instrumented.
option(MDEVIO_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
if(MDEVIO_BUILD_FUZZERS AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MDEVIO_BUILD_FUZZERS needs clang (CXX=clang++-14), not ${CMAKE_CXX_COMPILER_ID}")
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(MdevioWarnings)
include(GNUInstallDirs)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
# ROS 1 bag reader and node, optional (MDEVIO_WITH_ROS: AUTO, ON, OFF; docs/ros_node.md).
include(MdevioRos)

# factors/: header-only, Eigen + Ceres only.
add_subdirectory(factors)

# Everything below may use OpenCV and the rest of the project.
add_subdirectory(frontend)
add_subdirectory(evaluation)
add_subdirectory(datasets)
add_subdirectory(depth)
add_subdirectory(backend)
# cmake --install: headers, libraries and the mdevio package config (README "Installing").
include(MdevioInstall)

if(MDEVIO_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(MDEVIO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MDEVIO_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
