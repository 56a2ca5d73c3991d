cmake_minimum_required(VERSION 3.25)
# C is enabled on purpose: PCL's io component pulls VTK, whose config needs MPI::MPI_C.
project(panicle3d VERSION 0.3.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
include(GNUInstallDirs)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(PANICLE3D_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(PANICLE3D_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PANICLE3D_BUILD_BENCH "Build the benchmarks" ON)
option(PANICLE3D_FUZZ "Build only the libFuzzer targets of fuzz/ (needs clang; see scripts/fuzz)" OFF)
option(PANICLE3D_CHECK_FORMAT "Add the test Format.ClangFormat (scripts/check-format.sh: the tracked C++ files against .clang-format)" OFF)

# The instruction set Release builds may use everywhere. The AVX2 and AVX-512 voxel tests
# (carving/voxel_test.cc) have their own target attributes and are chosen at run time
# from the CPU's features, whatever this is.
set(PANICLE3D_MARCH "x86-64-v2" CACHE STRING
  "-march= of Release builds: x86-64-v2 (the default: CPUs with SSE4.2 and POPCNT), native (the building machine's CPU; the binaries may not run on others), another -march value, or empty for the compiler's default")
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
if(NOT PANICLE3D_MARCH STREQUAL "")
  include(CheckCXXCompilerFlag)
  string(MAKE_C_IDENTIFIER "PANICLE3D_MARCH_${PANICLE3D_MARCH}_WORKS" march_works)
  check_cxx_compiler_flag(-march=${PANICLE3D_MARCH} ${march_works})
  if(NOT ${march_works})
    message(FATAL_ERROR "PANICLE3D_MARCH=${PANICLE3D_MARCH}: ${CMAKE_CXX_COMPILER} rejects -march=${PANICLE3D_MARCH}")
  endif()
  string(APPEND CMAKE_CXX_FLAGS_RELEASE " -march=${PANICLE3D_MARCH}")
endif()
add_compile_options(-Wall -Wextra -Wpedantic)
# Never fuse a*b+c: the exact double-precision voxel test, which the SIMD kernels inline
# for the lanes its float shortcut is unsure of, must round as in the scalar and dense
# carvers even where FMA is available (-march=native, target attributes).
add_compile_options(-ffp-contract=off)
if(PANICLE3D_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# The package config (cmake/panicle3dConfig.cmake.in) finds the same OpenCV modules.
set(PANICLE3D_OPENCV_COMPONENTS core imgproc imgcodecs calib3d)
find_package(OpenCV REQUIRED COMPONENTS ${PANICLE3D_OPENCV_COMPONENTS})
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)

# The fuzz build is its own configuration: the readers and nothing else (no torch, PCL,
# tests or CLI), all instrumented for libFuzzer.
if(PANICLE3D_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()

add_subdirectory(src)
add_subdirectory(apps)
if(PANICLE3D_BUILD_TESTS OR PANICLE3D_BUILD_BENCH)
  add_subdirectory(tests/browser)
endif()
if(PANICLE3D_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(PANICLE3D_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
