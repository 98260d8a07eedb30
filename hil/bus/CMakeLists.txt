# armlab::hil_bus: the servo bus the controller talks to. Each servo's control table and
# profile generator (servo.cpp), its firmware position loop and DC motor (servo_drive.cpp),
# the half-duplex line with its instructions and faults (bus*.cpp), and the pseudo-terminal
# it answers on (pty.cpp, serial_link.cpp). No OpenCV, no MuJoCo: the joints it drives are a
# JointPlant (bus.hpp) the world implements.
add_library(armlab_hil_bus
  src/bus.cpp
  src/bus_instructions.cpp
  src/pty.cpp
  src/serial_link.cpp
  src/servo.cpp
  src/servo_drive.cpp
)
add_library(armlab::hil_bus ALIAS armlab_hil_bus)
target_include_directories(armlab_hil_bus PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armlab_hil_bus PUBLIC armlab::common PRIVATE armlab::io spdlog::spdlog
                                                                  Threads::Threads)
