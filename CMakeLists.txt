cmake_minimum_required(VERSION 3.25)
project(grasp VERSION 0.1.0 DESCRIPTION "Minimum-torque prediction of the human tripod grasp"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(GRASP_BUILD_TESTS "Build the tests" ON)
option(GRASP_BUILD_SERVICE "Build the gRPC server and clients (needs gRPC, protobuf, spdlog)" ON)
option(GRASP_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(GRASP_BUILD_BENCHMARKS "Build the benchmarks (Google Benchmark)" ON)
option(GRASP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GRASP_FUZZ "Build the libFuzzer harness (clang; implies the sanitizers)" OFF)
option(GRASP_HEADER_CHECK "Compile every header of the core, the server and the C++ client alone (each includes what it uses)" OFF)
option(GRASP_FULL_SEARCH_CHECK "Build and test the full check of the grip-force search (100,000 hard and 1,000 soft conditions, optimised; about a minute on 2 cores)" ON)

# Warnings and build options as a target that the project's targets link to, never global flags.
# Debug builds are -O1: Eigen at -O0 makes the test suite about 100x slower.
add_library(grasp_compile_options INTERFACE)
add_library(grasp::compile_options ALIAS grasp_compile_options)
target_compile_options(grasp_compile_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                       -Wno-sign-conversion $<$<BOOL:${GRASP_WARNINGS_AS_ERRORS}>:-Werror>
                       $<$<CONFIG:Debug>:-O1>)
if(GRASP_FUZZ)
  target_compile_options(grasp_compile_options INTERFACE -fsanitize=fuzzer-no-link)
endif()
if(GRASP_SANITIZE OR GRASP_FUZZ)
  target_compile_options(grasp_compile_options INTERFACE -fsanitize=address,undefined
                         -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(grasp_compile_options INTERFACE -fsanitize=address,undefined)
endif()

if(GRASP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

include(cmake/header_check.cmake)
add_subdirectory(core)
if(GRASP_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(GRASP_BUILD_SERVICE)
  find_package(Protobuf REQUIRED)
  find_package(gRPC CONFIG REQUIRED)
  find_package(spdlog REQUIRED)
  find_package(prometheus-cpp CONFIG REQUIRED)
  find_package(CLI11 CONFIG REQUIRED)  # Debian libcli11-dev, header-only: both command lines
  include(GNUInstallDirs)
  add_subdirectory(proto)
  add_subdirectory(server)
  add_subdirectory(client)
  include(cmake/packaging.cmake)  # cmake --install, find_package(grasp), cpack -G DEB
  if(GRASP_BUILD_TESTS)
    add_subdirectory(tests)
  endif()
  if(GRASP_FUZZ)
    add_subdirectory(fuzz)
  endif()
endif()
