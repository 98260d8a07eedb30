# armlab::controller: the arm-side library (serial port, packet exchange; the control loop
# comes with the controller issue). Depends on common/ only: no OpenCV, no Eigen, no host.
add_library(armlab_controller
  src/bus_master.cpp
  src/command_codec.cpp
  src/command_lock.cpp
  src/command_server.cpp
  src/command_server_sessions.cpp
  src/bus_budget.cpp
  src/bus_procedure.cpp
  src/command_gate.cpp
  src/control_core.cpp
  src/control_loop.cpp
  src/gripper_loop.cpp
  src/motion_generator.cpp
  src/packet_port.cpp
  src/trajectory.cpp
  src/trajectory_validation.cpp
  src/serial_baud.cpp
  src/serial_port.cpp
  src/servo_watch.cpp
  src/session_pool.cpp
  src/setpoint_limiter.cpp
  src/state_stream.cpp
)
add_library(armlab::controller ALIAS armlab_controller)
target_include_directories(armlab_controller PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armlab_controller PUBLIC armlab::common Threads::Threads PRIVATE armlab::options armlab::proto armlab::io armlab::auth spdlog::spdlog)

add_executable(armlab-controller src/main.cpp)
target_link_libraries(armlab-controller PRIVATE armlab::controller armlab::io armlab::options CLI11::CLI11 spdlog::spdlog)

# armlab-dxl: a bus diagnostic (scan, ping, read, write) for the real arm or the emulator.
add_executable(armlab-dxl src/dxl_tool.cpp)
target_link_libraries(armlab-dxl PRIVATE armlab::controller armlab::options CLI11::CLI11)
