find_package(GTest REQUIRED)
include(GoogleTest)

# Test support: start processes, read their ready lines, clean up.
add_library(armlab_test_support support/process.cpp)
target_include_directories(armlab_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(armlab_test_support PUBLIC armlab::common PRIVATE armlab::options)
if(ARMLAB_SANITIZE)
  target_compile_definitions(armlab_test_support PUBLIC ARMLAB_SANITIZED=1)  # support/sanitizers.hpp
endif()

# The tiers, one folder and one ctest label each (scripts/test runs them in this order):
#   unit/<library>/  no processes; one binary per library, armlab_unit_<library>_tests, so a
#                    change to one library rebuilds and reruns its own tests only
#   threads/         in-process tests that start threads (scripts/test-threads: ThreadSanitizer)
#   functional/      real processes speaking real bytes over a pty and protobuf over TCP
#   system/          whole systems: the contests end to end, lockstep evaluation at scale
#   deploy/, browser/ the packages and the aarch64 controller; the station in Chromium
find_package(nlohmann_json REQUIRED)
set(_armlab_test_targets armlab_test_support)
# armlab_unit_test(LIBRARY LINKS...): tests/unit/LIBRARY/*_test.cpp (the allocation-counting
# *_alloc_test.cpp files have binaries of their own) linked with LINKS.
function(armlab_unit_test library)
  file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/${library}/*_test.cpp)
  list(FILTER _sources EXCLUDE REGEX "_alloc_test\\.cpp$")
  set(_t armlab_unit_${library}_tests)
  add_executable(${_t} ${_sources})
  target_link_libraries(${_t} PRIVATE ${ARGN} armlab_test_support armlab::options GTest::gtest_main GTest::gmock)
  target_compile_definitions(${_t} PRIVATE ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # Named LIBRARY.Suite.Test in ctest: `ctest -R '^vision\.'` runs one library's tests.
  gtest_discover_tests(${_t} DISCOVERY_TIMEOUT 60 TEST_PREFIX "${library}." PROPERTIES LABELS unit)
  set_property(GLOBAL APPEND PROPERTY ARMLAB_TEST_TARGETS ${_t})
endfunction()

armlab_unit_test(common armlab::common armlab::auth armlab::kinematics armlab::workspace)
armlab_unit_test(io armlab::io armlab::common)
armlab_unit_test(controller armlab::controller armlab::hil armlab::proto armlab::io armlab::common)
if(ARMLAB_COMPONENTS STREQUAL "all")
  # camera_test detects the rendered AprilTags with libapriltag (target from hil/CMakeLists.txt).
  armlab_unit_test(hil armlab::hil armlab::host_motion armlab::host_clients armlab::common PkgConfig::ARMLAB_APRILTAG)
  armlab_unit_test(clients armlab::host_clients armlab::common armlab::proto)
  armlab_unit_test(motion armlab::host_motion armlab::controller armlab::kinematics armlab::common)
  armlab_unit_test(vision armlab::host_vision armlab::hil armlab::host_clients armlab::common
                   PkgConfig::ARMLAB_APRILTAG nlohmann_json::nlohmann_json)
  armlab_unit_test(score armlab::host_score armlab::hil armlab::common nlohmann_json::nlohmann_json)
  armlab_unit_test(task armlab::host_task armlab::host_score armlab::hil armlab::common)
  armlab_unit_test(ops armlab::host_ops armlab::kinematics armlab::common)
  armlab_unit_test(cli armlab::host_cli armlab::common)
  # The physics twin (MuJoCo; hil/world).
  if(TARGET armlab::hil_world)
    armlab_unit_test(physics armlab::hil_world armlab::hil_bus armlab::common)
  endif()
endif()

# The control cycle and the command server's state stream under a counting allocator
# (support/counting_allocator.hpp replaces the global operator new, so each has a binary of
# its own). Sanitizers bring their own allocator: built without them.
if(NOT ARMLAB_SANITIZE)
  add_executable(armlab_alloc_tests unit/controller/control_cycle_alloc_test.cpp)
  target_link_libraries(armlab_alloc_tests PRIVATE armlab::hil armlab::controller armlab_test_support
                        armlab::options GTest::gtest_main)
  target_compile_definitions(armlab_alloc_tests PRIVATE ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(armlab_alloc_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
  add_executable(armlab_stream_alloc_tests unit/controller/state_stream_alloc_test.cpp)
  target_link_libraries(armlab_stream_alloc_tests PRIVATE armlab::controller armlab::io armlab::proto
                        armlab_test_support armlab::options GTest::gtest_main)
  target_compile_definitions(armlab_stream_alloc_tests PRIVATE ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(armlab_stream_alloc_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endif()

# Every test that starts threads in one process: the controller's lock-free handoffs and its
# socket and loop threads, armlab::io's server thread and clients, armlab-hil's serial link,
# control interface and camera threads, and the control station's threads under a page's
# traffic (scripts/test-threads builds and runs these under ThreadSanitizer).
if(ARMLAB_COMPONENTS STREQUAL "all")
  file(GLOB ARMLAB_THREAD_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/threads/*_test.cpp)
  add_executable(armlab_thread_tests ${ARMLAB_THREAD_TESTS})
  target_link_libraries(armlab_thread_tests PRIVATE armlab::controller armlab::hil armlab::host_clients
                        armlab::host_vision armlab::proto armlab::io armlab::host_station
                        PkgConfig::ARMLAB_HTTPLIB armlab_test_support armlab::options GTest::gtest_main
                        Threads::Threads)
  target_compile_definitions(armlab_thread_tests PRIVATE ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(armlab_thread_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS threads)
endif()

# armlab_process_tests(NAME FOLDER LABEL [PROPERTIES...]): FOLDER/*_test.cpp against the real
# programs, whose paths the tests are given.
function(armlab_process_tests name folder label)
  file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cpp)
  add_executable(${name} ${_sources})
  target_link_libraries(${name} PRIVATE armlab::common armlab::controller armlab::hil armlab::host_clients
                        armlab::host_vision armlab::host_score armlab::io armlab::kinematics armlab::proto
                        armlab::auth nlohmann_json::nlohmann_json armlab_test_support armlab::options
                        GTest::gtest_main Threads::Threads)
  target_compile_definitions(${name} PRIVATE
    ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    ARMLAB_HIL_EXE="$<TARGET_FILE:armlab-hil>"
    ARMLAB_CONTROLLER_EXE="$<TARGET_FILE:armlab-controller>"
    ARMLAB_HOST_EXE="$<TARGET_FILE:armlab-host>")
  add_dependencies(${name} armlab-hil armlab-controller armlab-host)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${label} ${ARGN})
  set_property(GLOBAL APPEND PROPERTY ARMLAB_TEST_TARGETS ${name})
endfunction()

if(ARMLAB_COMPONENTS STREQUAL "all")
  armlab_process_tests(armlab_functional_tests functional functional)
  # The contests end to end (and click to grab / drop): each a minute or more of paced motion
  # with the camera; one at a time (RUN_SERIAL), so that a test beside them does not starve
  # their emulated bus.
  armlab_process_tests(armlab_system_tests system system RUN_SERIAL TRUE TIMEOUT 900)
  # Evaluation at scale: lockstep runs are reproducible; scripts/evaluate's batch and report.
  if(NOT ARMLAB_SANITIZE)
    include(system/eval.cmake)
  endif()
endif()

# The soak's short version (scripts/soak; an hour of it in docs/soak.md): 30 s of pick 'n
# sort against a token-protected controller while scripts/hostile attacks the controller's and
# the emulator's ports; it fails unless every run scored in full and no stranger's command was
# taken. Not in sanitizer builds (scripts/soak builds its programs with scripts/build's flags).
if(NOT ARMLAB_SANITIZE AND ARMLAB_COMPONENTS STREQUAL "all")
  add_test(NAME soak_hostile_short COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/soak --minutes 0 --hostile)
  set_tests_properties(soak_hostile_short PROPERTIES LABELS system RUN_SERIAL TRUE TIMEOUT 300
                       ENVIRONMENT "ARMLAB_BUILD_DIR=${CMAKE_BINARY_DIR}")
endif()

# The architecture's folder rules (host/ never uses hil/, ...) on includes and target links.
add_test(NAME folder_rules
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-layout ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/layout-links.txt)
set_tests_properties(folder_rules PROPERTIES LABELS unit)
# The size rules: no source file over 500 lines, no function over 60 (docs/design.md).
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME size_rules COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check-size ${PROJECT_SOURCE_DIR})
set_tests_properties(size_rules PROPERTIES LABELS unit)

# Deployment: the controller-only build, the Debian packages, the aarch64 controller under qemu.
if(NOT ARMLAB_SANITIZE)
  add_subdirectory(deploy)
endif()


# The control station in a real browser (label browser): Debian's Chromium driven by
# playwright-core (host/station/web/node_modules, scripts/setup) against a whole emulated cell. Not in
# sanitizer builds: the page's timing (frames, the emergency stop) is what it checks.
find_program(ARMLAB_NODE node)
find_program(ARMLAB_CHROMIUM chromium)
if(NOT ARMLAB_SANITIZE AND ARMLAB_NODE AND ARMLAB_CHROMIUM AND ARMLAB_COMPONENTS STREQUAL "all")
  add_test(NAME station_browser
           COMMAND ${ARMLAB_NODE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/browser/station.test.mjs)
  set_tests_properties(station_browser PROPERTIES
                       LABELS browser TIMEOUT 900
                       ENVIRONMENT "ARMLAB_SOURCE=${PROJECT_SOURCE_DIR};ARMLAB_BUILD=${CMAKE_BINARY_DIR};ARMLAB_SCREENSHOTS=${CMAKE_BINARY_DIR}/screenshots;ARMLAB_CHROMIUM=${ARMLAB_CHROMIUM}")
endif()

# The tests' own code: -O0 under the sanitizers (the top CMakeLists.txt says why).
get_property(_armlab_tests GLOBAL PROPERTY ARMLAB_TEST_TARGETS)
foreach(_t armlab_test_support armlab_thread_tests ${_armlab_tests})
  if(TARGET ${_t})
    set_target_properties(${_t} PROPERTIES ARMLAB_TEST_CODE ON)
  endif()
endforeach()
