# armlab-hil in rooms, each one folder and one library (docs/design.md):
#   hil/bus     armlab::hil_bus     the servos and their line (no OpenCV, no MuJoCo)
#   hil/world   armlab::hil_world   the workspace: scenes, MuJoCo bodies and contacts, truth
#   hil/camera  armlab::hil_camera  the RGB-D camera: rendering, noise, recording
# and here armlab::hil, the servers that put them on the network (control, camera stream),
# and armlab-hil, the thin main.
add_subdirectory(bus)
add_subdirectory(world)
add_subdirectory(camera)

add_library(armlab_hil
  src/camera_server.cpp
  src/control_server.cpp
)
add_library(armlab::hil ALIAS armlab_hil)
target_include_directories(armlab_hil PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armlab_hil
  PUBLIC armlab::common armlab::workspace armlab::hil_bus armlab::hil_world armlab::hil_camera
  PRIVATE armlab::options armlab::proto armlab::io spdlog::spdlog Threads::Threads)

add_executable(armlab-hil src/main.cpp)
target_link_libraries(armlab-hil PRIVATE armlab::hil armlab::io armlab::options CLI11::CLI11 spdlog::spdlog)
