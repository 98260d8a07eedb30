# Benchmarks: the Dynamixel codec's throughput (Google Benchmark) and the round trip of a
# Fast Sync Read against the emulator (a plain harness that starts armlab-hil). scripts/bench
# builds and runs both.
find_package(benchmark REQUIRED)

add_executable(codec_bench codec_bench.cpp)
target_link_libraries(codec_bench PRIVATE armlab::common armlab::options benchmark::benchmark)

# Analytic inverse kinematics against a damped-least-squares baseline (bench/ik_bench.cpp).
add_executable(ik_bench ik_bench.cpp)
target_link_libraries(ik_bench PRIVATE armlab::host_motion armlab::kinematics benchmark::benchmark armlab::options)
target_compile_definitions(ik_bench PRIVATE ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Planning time of a full pick-and-place (bench/plan_bench.cpp).
add_executable(plan_bench plan_bench.cpp)
target_link_libraries(plan_bench PRIVATE armlab::host_motion armlab::kinematics benchmark::benchmark armlab::options)
target_compile_definitions(plan_bench PRIVATE ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(hil_turnaround hil_turnaround.cpp)
target_link_libraries(hil_turnaround PRIVATE armlab::controller armlab::common armlab::options)
# The process helpers of the tests; built here as well when the tests are off.
if(TARGET armlab_test_support)
  target_link_libraries(hil_turnaround PRIVATE armlab_test_support)
else()
  target_sources(hil_turnaround PRIVATE ${PROJECT_SOURCE_DIR}/tests/support/process.cpp)
  target_include_directories(hil_turnaround PRIVATE ${PROJECT_SOURCE_DIR}/tests)
endif()
target_compile_definitions(hil_turnaround PRIVATE
  ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ARMLAB_HIL_EXE="$<TARGET_FILE:armlab-hil>")
add_dependencies(hil_turnaround armlab-hil)

add_executable(controller_loop controller_loop.cpp)
target_link_libraries(controller_loop PRIVATE armlab::host_clients armlab::controller armlab::proto armlab::common armlab::options Threads::Threads)
if(TARGET armlab_test_support)
  target_link_libraries(controller_loop PRIVATE armlab_test_support)
else()
  target_sources(controller_loop PRIVATE ${PROJECT_SOURCE_DIR}/tests/support/process.cpp)
  target_include_directories(controller_loop PRIVATE ${PROJECT_SOURCE_DIR}/tests)
endif()
target_compile_definitions(controller_loop PRIVATE
  ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ARMLAB_HIL_EXE="$<TARGET_FILE:armlab-hil>"
  ARMLAB_CONTROLLER_EXE="$<TARGET_FILE:armlab-controller>")
add_dependencies(controller_loop armlab-hil armlab-controller)

# Nanoseconds per ControlCore::cycle() against the emulated servos in-process, the emulator's
# own time taken out (bench/control_cycle_bench.cpp).
add_executable(control_cycle_bench control_cycle_bench.cpp)
target_link_libraries(control_cycle_bench PRIVATE armlab::controller armlab::hil armlab::common benchmark::benchmark armlab::options)
target_include_directories(control_cycle_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(control_cycle_bench PRIVATE ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Milliseconds per 1280x720 colour + depth frame of the twin's camera renderer (hil/camera.hpp).
add_executable(render_bench render_bench.cpp)
target_link_libraries(render_bench PRIVATE armlab::hil armlab::kinematics benchmark::benchmark armlab::options)

# Tags, calibration, blocks and one frame's perception per 1280x720 twin frame, one core
# (bench/vision_bench.cpp).
add_executable(vision_bench vision_bench.cpp)
target_link_libraries(vision_bench PRIVATE armlab::host_vision armlab::hil benchmark::benchmark armlab::options)
target_include_directories(vision_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# Microseconds per World::step of the workspace twin's physics (bench/world_bench.cpp).
add_executable(world_bench world_bench.cpp)
target_link_libraries(world_bench PRIVATE armlab::hil armlab::kinematics benchmark::benchmark)
target_compile_definitions(world_bench PRIVATE ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Microseconds per step of the physics twin (MuJoCo) with the arm and 6, 12, 20 blocks
# (bench/physics_bench.cpp), when hil/world is built.
if(TARGET armlab::hil_world)
  add_executable(physics_bench physics_bench.cpp)
  target_link_libraries(physics_bench PRIVATE armlab::hil_world benchmark::benchmark armlab::options)
  target_include_directories(physics_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit)
endif()
