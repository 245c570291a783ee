cmake_minimum_required(VERSION 3.25)
project(spir VERSION 0.2.0 DESCRIPTION "GPU-free SPIR compositing engine" LANGUAGES C CXX)

option(SPIR_BUILD_TESTS "Build the GoogleTest suites (CTest)" ON)
option(SPIR_BUILD_BENCH "Build the Google Benchmark suites" ON)
option(SPIR_BUILD_SAMPLES "Build the sample programs" ON)
option(SPIR_WERROR "Treat compiler warnings as errors" OFF)
option(SPIR_BUILD_FUZZERS "Build the fuzz targets as libFuzzer binaries (clang; tests/fuzz/README.md)" OFF)
set(SPIR_SANITIZE "" CACHE STRING "Sanitizers for every target: address, undefined, address,undefined or thread")
set(SPIR_DRIVER_FLAGS "" CACHE STRING
    "Extra compile options for the test programs and the samples' mains, which drive the libraries (scripts/sanitize gives -O1)")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(SpirWarnings)
include(SpirSanitizers)
set(SPIR_TEST_ENVIRONMENT "")
spir_enable_sanitizers("${SPIR_SANITIZE}")
if(SPIR_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SPIR_BUILD_FUZZERS needs clang (CXX=clang++); with another compiler the "
                        "fuzz targets build as corpus replays under SPIR_BUILD_TESTS")
  endif()
  # Coverage for libFuzzer in every target; the fuzz binaries link its main.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Public dependencies (their types appear in public headers).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
find_package(Threads REQUIRED)
# Private dependencies.
find_package(yaml-cpp REQUIRED)
find_package(libjpeg-turbo REQUIRED)

if(SPIR_BUILD_TESTS OR SPIR_BUILD_BENCH OR SPIR_BUILD_FUZZERS)
  enable_testing()
endif()
# The real data the tests and benchmarks read, beside the repository (never
# copied into it); they skip, saying so, when it is absent.
set(SPIR_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder with the shared real data (husky/, kitti06/)")

add_subdirectory(util)
add_subdirectory(raster)
add_subdirectory(engine)
add_subdirectory(log)

if(SPIR_BUILD_SAMPLES OR SPIR_BUILD_BENCH OR SPIR_BUILD_TESTS OR SPIR_BUILD_FUZZERS)
  # The samples' own dependencies (not the libraries'): command lines, JSON.
  find_package(CLI11 CONFIG REQUIRED)
  find_package(nlohmann_json 3 CONFIG REQUIRED)
  # The samples' parts, each included as "<part>/<name>.h" from samples/.
  add_subdirectory(samples/sim)
  add_subdirectory(samples/replay)
endif()
if(SPIR_BUILD_SAMPLES OR SPIR_BUILD_TESTS OR SPIR_BUILD_FUZZERS)
  add_subdirectory(samples/study)
  add_subdirectory(samples/input)
  add_subdirectory(samples/web)
  add_subdirectory(samples/live)
endif()
if(SPIR_BUILD_SAMPLES)
  add_subdirectory(samples)
endif()

if(SPIR_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(SPIR_BUILD_TESTS OR SPIR_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
if(SPIR_BUILD_BENCH)
  add_subdirectory(bench)
endif()

include(SpirPackage)
