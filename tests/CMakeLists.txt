find_package(GTest REQUIRED)
include(GoogleTest)

# Test support: start processes, read their ready lines, clean up.
add_library(armlab_test_support support/process.cpp)
target_include_directories(armlab_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(armlab_test_support PUBLIC armlab::common PRIVATE armlab::options)

# Unit tests of the pure libraries: one binary, every tests/unit/*_test.cpp.
file(GLOB ARMLAB_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cpp)
add_executable(armlab_unit_tests ${ARMLAB_UNIT_TESTS})
target_link_libraries(armlab_unit_tests PRIVATE armlab::common armlab::hil armlab::controller armlab::kinematics armlab::host armlab_test_support
                      armlab::options GTest::gtest_main GTest::gmock)
target_compile_definitions(armlab_unit_tests PRIVATE ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(armlab_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
# camera_test detects the rendered AprilTags with libapriltag (target from hil/CMakeLists.txt).
target_link_libraries(armlab_unit_tests PRIVATE PkgConfig::ARMLAB_APRILTAG)
target_link_libraries(armlab_unit_tests PRIVATE armlab::host_vision armlab::host_task)
target_link_libraries(armlab_unit_tests PRIVATE armlab::io armlab::auth)
# Contest scoring (host/task/score.hpp), and its JSON read back.
find_package(nlohmann_json REQUIRED)
target_link_libraries(armlab_unit_tests PRIVATE armlab::host_task_score nlohmann_json::nlohmann_json)

# Functional tests: real processes speaking real bytes over a pty and protobuf over TCP.
file(GLOB ARMLAB_FUNCTIONAL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/functional/*_test.cpp)
find_package(nlohmann_json REQUIRED)
add_executable(armlab_functional_tests ${ARMLAB_FUNCTIONAL_TESTS})
target_link_libraries(armlab_functional_tests PRIVATE armlab::common armlab::controller armlab::hil armlab::host armlab::host_vision armlab::host_task_score armlab::io armlab::kinematics armlab::proto nlohmann_json::nlohmann_json
                      armlab_test_support armlab::options GTest::gtest_main Threads::Threads)
target_compile_definitions(armlab_functional_tests PRIVATE
  ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ARMLAB_HIL_EXE="$<TARGET_FILE:armlab-hil>"
  ARMLAB_CONTROLLER_EXE="$<TARGET_FILE:armlab-controller>"
  ARMLAB_HOST_EXE="$<TARGET_FILE:armlab-host>")
add_dependencies(armlab_functional_tests armlab-hil armlab-controller armlab-host)
target_link_libraries(armlab_functional_tests PRIVATE armlab::auth)
gtest_discover_tests(armlab_functional_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS functional)

# The tasks end to end (contests, click to grab / drop): the same kind of test, each a minute
# or more of paced motion with the camera; run one at a time (RUN_SERIAL), so that a test
# beside them does not starve their emulated bus.
file(GLOB ARMLAB_TASK_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tasks/*_test.cpp)
add_executable(armlab_task_tests ${ARMLAB_TASK_TESTS})
target_link_libraries(armlab_task_tests PRIVATE armlab::common armlab::controller armlab::hil armlab::host
                      armlab::host_vision armlab::host_task_score armlab::io armlab::proto
                      armlab_test_support armlab::options GTest::gtest_main Threads::Threads)
target_include_directories(armlab_task_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/functional)
target_compile_definitions(armlab_task_tests PRIVATE
  ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ARMLAB_HIL_EXE="$<TARGET_FILE:armlab-hil>"
  ARMLAB_CONTROLLER_EXE="$<TARGET_FILE:armlab-controller>"
  ARMLAB_HOST_EXE="$<TARGET_FILE:armlab-host>")
add_dependencies(armlab_task_tests armlab-hil armlab-controller armlab-host)
gtest_discover_tests(armlab_task_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS functional RUN_SERIAL TRUE TIMEOUT 900)

# Every test that starts threads in one process: the controller's lock-free handoffs and its
# socket and loop threads, armlab::io's server thread and clients, armlab-hil's serial link,
# control interface and camera threads, and the control station's threads under a page's
# traffic (scripts/test-threads builds and runs these under ThreadSanitizer).
file(GLOB ARMLAB_THREAD_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/threads/*_test.cpp)
add_executable(armlab_thread_tests ${ARMLAB_THREAD_TESTS})
target_link_libraries(armlab_thread_tests PRIVATE armlab::controller armlab::hil armlab::host armlab::proto
                      armlab::io armlab::host_station PkgConfig::ARMLAB_HTTPLIB armlab_test_support
                      armlab::options GTest::gtest_main Threads::Threads)
target_compile_definitions(armlab_thread_tests PRIVATE ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(armlab_thread_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# The control cycle under a counting allocator (replaces the global operator new, so it
# has a binary of its own). Sanitizers bring their own allocator: built without them.
if(NOT ARMLAB_SANITIZE)
  add_executable(armlab_alloc_tests alloc/control_cycle_alloc_test.cpp)
  target_link_libraries(armlab_alloc_tests PRIVATE armlab::hil armlab::controller armlab_test_support
                        armlab::options GTest::gtest_main)
  target_compile_definitions(armlab_alloc_tests PRIVATE ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(armlab_alloc_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
  # The command server's state stream (encoding and framed writes) under the same allocator.
  add_executable(armlab_stream_alloc_tests alloc/state_stream_alloc_test.cpp)
  target_link_libraries(armlab_stream_alloc_tests PRIVATE armlab::controller armlab::io armlab::proto
                        armlab::options GTest::gtest_main)
  target_compile_definitions(armlab_stream_alloc_tests PRIVATE ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(armlab_stream_alloc_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endif()

# The architecture's folder rules (host/ never uses hil/, ...) on includes and target links.
add_test(NAME folder_rules
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-layout ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/layout-links.txt)
set_tests_properties(folder_rules PROPERTIES LABELS unit)

# Deployment: the controller-only build, the Debian packages, the aarch64 controller under qemu.
if(NOT ARMLAB_SANITIZE)
  add_subdirectory(deploy)
endif()

# Evaluation: whole systems in lockstep simulated time (scripts/eval-run, scripts/evaluate).
if(NOT ARMLAB_SANITIZE AND ARMLAB_COMPONENTS STREQUAL "all")
  add_subdirectory(eval)
endif()

# The control station in a real browser (label browser): Debian's Chromium driven by
# playwright-core (host/web/node_modules, scripts/setup) against a whole emulated cell. Not in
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
foreach(_t armlab_test_support armlab_unit_tests armlab_functional_tests armlab_task_tests armlab_thread_tests)
  if(TARGET ${_t})
    set_target_properties(${_t} PROPERTIES ARMLAB_TEST_CODE ON)
  endif()
endforeach()
