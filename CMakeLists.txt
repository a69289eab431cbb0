# 3.20: the scripts and docs run the tests with `ctest --test-dir` (Debian 12 ships CMake 3.25).
cmake_minimum_required(VERSION 3.20)
project(sceneflow VERSION 0.1.0 LANGUAGES CXX)

option(SCENEFLOW_BUILD_TESTS "Build the GoogleTest suite (run with ctest)" OFF)
option(SCENEFLOW_BUILD_BENCHMARKS "Build the Google Benchmark executables" OFF)
option(SCENEFLOW_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
option(SCENEFLOW_WITH_CUDA "Build CUDA kernels beside the CPU ones (reserved)" OFF)
option(SCENEFLOW_BUILD_PYTHON "Build the Python module (import sceneflow; needs pybind11 and NumPy)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  message(STATUS "No build type given; the scripts pass -DCMAKE_BUILD_TYPE=Release")
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(SceneflowDefaults)
include(SceneflowDependencies)

add_subdirectory(src)
add_subdirectory(apps/sceneflow)
if(SCENEFLOW_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(SCENEFLOW_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SCENEFLOW_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(SCENEFLOW_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

include(SceneflowInstall)
