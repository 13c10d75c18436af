cmake_minimum_required(VERSION 3.25)
project(powderflow VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# x86-64-v3 (AVX2, FMA) is what every machine of this project has; set
# POWDERFLOW_ARCH= (empty) for a portable build.
set(POWDERFLOW_ARCH "x86-64-v3" CACHE STRING "-march value for Release builds")
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
if(POWDERFLOW_ARCH)
  add_compile_options($<$<CONFIG:Release>:-march=${POWDERFLOW_ARCH}>)
endif()
add_compile_options(-Wall -Wextra)

option(POWDERFLOW_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
if(POWDERFLOW_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # GCC 12 under -fsanitize=address warns inside libstdc++'s <regex> (a false positive,
  # gcc.gnu.org/bugzilla PR 105616); the Release build keeps the warning for our code.
  add_compile_options($<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
endif()
# ThreadSanitizer for the OpenMP engine; see docs/reliability.md for libgomp.
option(POWDERFLOW_TSAN "Build with ThreadSanitizer" OFF)
if(POWDERFLOW_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
# libFuzzer targets in bench/fuzz (clang only); bench/fuzz/run_fuzzers.sh sets this.
option(POWDERFLOW_FUZZ "Build the libFuzzer targets (clang, ASan + UBSan)" OFF)
if(POWDERFLOW_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "POWDERFLOW_FUZZ needs clang (libFuzzer): CXX=clang++-14")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
set(HDF5_PREFER_PARALLEL OFF)
find_package(HDF5 REQUIRED COMPONENTS C HL)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(ZLIB REQUIRED)

add_subdirectory(io)
add_subdirectory(sim)
add_subdirectory(analysis)
add_subdirectory(viz)
add_subdirectory(apps)
# Benchmarks print figures and are not tests; the sanitizer stage of
# scripts/test.sh skips them to save build time.
option(POWDERFLOW_BUILD_BENCH "Build the benchmark programs in bench/" ON)
if(POWDERFLOW_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(POWDERFLOW_FUZZ)
  add_subdirectory(bench/fuzz)
endif()

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
