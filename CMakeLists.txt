cmake_minimum_required(VERSION 3.22)
# RelWithDebInfo (the default) keeps line tables only (-g1): enough for backtraces and the
# sanitizers' reports, and a third less compile time than full -g on the Eigen-heavy sources.
# Configure with -DCMAKE_BUILD_TYPE=Debug for a debugger session. (A cache entry made before
# project(): CMake's own default, -O2 -g, would come after an _INIT value and win.)
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG" CACHE STRING "Flags for RelWithDebInfo builds")
project(armlab VERSION 0.1.0 LANGUAGES CXX)

option(ARMLAB_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(ARMLAB_BUILD_TESTS "Build the unit, functional and integration tests" ON)
option(ARMLAB_BUILD_BENCHMARKS "Build the benchmarks (Google Benchmark)" ON)
option(ARMLAB_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; scripts/fuzz)" OFF)
set(ARMLAB_SANITIZE "" CACHE STRING "Sanitizers to build with: empty, address, undefined, address;undefined, thread")
# controller: armlab-controller and armlab-dxl with proto, common and io only (the arm's
# companion computer, the aarch64 cross build): no Eigen, OpenCV, libapriltag or JSON.
set(ARMLAB_COMPONENTS "all" CACHE STRING "What to build: all, or controller (the arm-side programs alone)")
set_property(CACHE ARMLAB_COMPONENTS PROPERTY STRINGS all controller)
if(NOT ARMLAB_COMPONENTS MATCHES "^(all|controller)$")
  message(FATAL_ERROR "ARMLAB_COMPONENTS '${ARMLAB_COMPONENTS}': must be all or controller")
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# ccache hashes paths relative to the checkout and not the build folder, so that another
# build folder or clone of the same sources (the demo's and the tests' build, a deployment
# test's scratch build, CI's clone) hits what was compiled before.
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER env CCACHE_BASEDIR=${PROJECT_SOURCE_DIR} CCACHE_NOHASHDIR=true
      ${CCACHE_PROGRAM})
endif()

# Warnings and sanitizers apply to the project's own targets through this interface library.
add_library(armlab_options INTERFACE)
add_library(armlab::options ALIAS armlab_options)
target_compile_features(armlab_options INTERFACE cxx_std_20)
target_compile_options(armlab_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion)
if(ARMLAB_WERROR)
  target_compile_options(armlab_options INTERFACE -Werror)
endif()
if(ARMLAB_SANITIZE)
  string(REPLACE ";" "," _armlab_san "${ARMLAB_SANITIZE}")
  # -O1, as the sanitizers' own documentation advises: half the compile time of -O2 under
  # AddressSanitizer (world.cpp: 40 s against 83 s), with the stack traces still exact. The
  # tests' own code (targets with ARMLAB_TEST_CODE set) at -O0: it drives the libraries and
  # the daemons, which do the work, and compiles in 60 % of the time (camera_test: 59 s
  # against 97 s).
  target_compile_options(armlab_options INTERFACE
                         $<IF:$<BOOL:$<TARGET_PROPERTY:ARMLAB_TEST_CODE>>,-O0,-O1>
                         -fsanitize=${_armlab_san} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(armlab_options INTERFACE -fsanitize=${_armlab_san})
  # GCC warns that ThreadSanitizer does not model atomic_thread_fence, which ASIO's handler
  # invocation uses; its queues also take a mutex, which TSan does see.
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-Wno-tsan ARMLAB_HAS_WNO_TSAN)
  if("thread" IN_LIST ARMLAB_SANITIZE AND ARMLAB_HAS_WNO_TSAN)
    target_compile_options(armlab_options INTERFACE -Wno-tsan)
  endif()
endif()

# libFuzzer's coverage on every project target; the fuzz targets link its driver.
if(ARMLAB_FUZZ)
  target_compile_options(armlab_options INTERFACE -fsanitize=fuzzer-no-link)
endif()

find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
# The controller's challenge-response authentication (HMAC-SHA256, common/auth.hpp).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
set(ARMLAB_FOLDERS proto common io controller)
if(ARMLAB_COMPONENTS STREQUAL "all")
  # libapriltag (the twin draws its tags, the host detects them) ships no CMake package.
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(ARMLAB_APRILTAG REQUIRED IMPORTED_TARGET GLOBAL apriltag)
  find_library(ARMLAB_APRILTAG_UTILS apriltag-utils HINTS ${ARMLAB_APRILTAG_LIBRARY_DIRS} REQUIRED)
  list(APPEND ARMLAB_FOLDERS hil host)
endif()

include(cmake/ArmlabLayout.cmake)
foreach(folder IN LISTS ARMLAB_FOLDERS)
  add_subdirectory(${folder})
  armlab_layout_folder(${CMAKE_CURRENT_SOURCE_DIR}/${folder})
endforeach()

if(ARMLAB_COMPONENTS STREQUAL "all")
  if(ARMLAB_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
  endif()
  add_subdirectory(python)  # the Python package's messages (python3-armlab; python/run-tests)
  if(ARMLAB_FUZZ)
    add_subdirectory(tests/fuzz)
  endif()
  if(ARMLAB_BUILD_BENCHMARKS)
    add_subdirectory(bench)
  endif()
endif()
# Install rules and the Debian packages (scripts/package).
include(cmake/ArmlabPackaging.cmake)

# The target graph for the folder-rule check (scripts/check-layout, the test folder_rules).
armlab_write_link_map(${CMAKE_BINARY_DIR}/layout-links.txt)
