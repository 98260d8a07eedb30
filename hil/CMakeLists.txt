# armlab::hil: the servo-bus emulator and the workspace twin (world physics, the camera
# renderer, its stream and recorder). armlab-hil is its thin main.
add_library(armlab_hil
  src/bus.cpp
  src/bus_instructions.cpp
  src/camera_board.cpp
  src/camera_config.cpp
  src/camera_noise.cpp
  src/camera_objects.cpp
  src/camera_render.cpp
  src/camera_target.cpp
  src/checkerboard.cpp
  src/camera_server.cpp
  src/contest_scenes.cpp
  src/control_server.cpp
  src/pty.cpp
  src/recorder.cpp
  src/scene.cpp
  src/scene_tracker.cpp
  src/serial_link.cpp
  src/servo.cpp
  src/world.cpp
  src/world_contact.cpp
  src/world_geometry.cpp
  src/world_ride.cpp
  src/world_settle.cpp
  src/world_topple.cpp
)
add_library(armlab::hil ALIAS armlab_hil)
target_include_directories(armlab_hil PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armlab_hil PUBLIC armlab::common armlab::workspace PRIVATE armlab::options armlab::proto Threads::Threads)
target_link_libraries(armlab_hil PRIVATE armlab::io spdlog::spdlog)
# The camera renderer draws the AprilTags from libapriltag's family (apriltag_to_image;
# image_u8_destroy lives in libapriltag-utils; both found in the top-level CMakeLists.txt).
target_link_libraries(armlab_hil PRIVATE PkgConfig::ARMLAB_APRILTAG ${ARMLAB_APRILTAG_UTILS})

# Recorded frames (hil/src/recorder.cpp, the one translation unit with OpenCV): PNG files;
# the ground truth's JSON is written by armlab::workspace (armlab/common/recording.hpp).
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
target_include_directories(armlab_hil SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(armlab_hil PRIVATE ${OpenCV_LIBS})

add_executable(armlab-hil src/main.cpp)
target_link_libraries(armlab-hil PRIVATE armlab::hil armlab::io armlab::options CLI11::CLI11 spdlog::spdlog)
add_subdirectory(physics)
