cmake_minimum_required(VERSION 3.25)
project(kairos VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(KAIROS_BUILD_TESTS "Build the GoogleTest suites" ON)
option(KAIROS_WERROR "Treat warnings in Kairos code as errors" OFF)
option(KAIROS_FUZZ "Build the libFuzzer targets in tests/fuzz (clang; everything with ASan and UBSan)" OFF)
if(KAIROS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "KAIROS_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(Threads REQUIRED)

# Warnings for our own code only (generated code gets its own flags later).
add_library(kairos_warnings INTERFACE)
target_compile_options(kairos_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
if(KAIROS_WERROR)
  target_compile_options(kairos_warnings INTERFACE -Werror)
endif()

# Code that runs once per process or per test, not on a step's path (command lines,
# the scenario loader, the launcher, the unit tests' own bodies): -O1 in
# Release. Optimising it at -O3 took about half of a clean build's compile
# time on a 2-core machine and buys nothing measurable; the numerics it calls
# stay at -O3 in their own libraries. Results do not change: without
# -ffast-math and FMA (no -march), GCC's levels give the same floating point.
# GCC 12's flow-based warnings are wrong at -O1 in the standard library's
# own code (-Wmaybe-uninitialized on std::optional members of a copied
# FollowerSpec, -Warray-bounds and -Wstringop-overflow on a std::string's
# memcpy), so those are off where -O1 is on; the -O3 build keeps them.
set(KAIROS_COLD_OPTIONS
    $<$<CONFIG:Release>:-O1$<SEMICOLON>-Wno-maybe-uninitialized$<SEMICOLON>-Wno-array-bounds$<SEMICOLON>-Wno-stringop-overflow>)
add_library(kairos_cold_code INTERFACE)
target_compile_options(kairos_cold_code INTERFACE ${KAIROS_COLD_OPTIONS})

# The transport adapters and the processes' DDS glue (participants, readers,
# writers, the per-step message handling around the numerics): -O2 in
# Release. Their time is Fast DDS's, not their own code's; -O3 cost about a
# third more compile time for them (kairos-agent's agent_process.cpp: 47 s
# at -O3, 27 s at -O2) and nothing measurable. The numerics they call
# (kairos_agent_core, kairos_plant, kairos_sim_core, kairos_bus, kairos_common)
# stay at -O3; results do not change (see kairos_cold_code).
add_library(kairos_transport_code INTERFACE)
target_compile_options(kairos_transport_code INTERFACE $<$<CONFIG:Release>:-O2>)

# Where the plotting script and scenarios live, baked into the tools so that
# an installed-in-place build finds them without flags.
set(KAIROS_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
# Every tool lands in build/bin, so that kairos-launch finds its siblings.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(plant)
add_subdirectory(leader)
add_subdirectory(attacker)
add_subdirectory(agent)
add_subdirectory(sim)
add_subdirectory(tools)
# The heap-allocation counter shared by the allocation tests and the micro benchmarks.
add_subdirectory(tests/support)

option(KAIROS_BUILD_BENCH "Build the benchmarks (bench/)" ON)
if(KAIROS_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(KAIROS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(KAIROS_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
