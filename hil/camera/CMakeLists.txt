# armlab::hil_camera: the twin's RGB-D camera. It renders the world's bodies at their poses
# (camera_render.cpp, camera_objects.cpp, camera_board.cpp with the AprilTags), adds the
# sensor's noise (camera_noise.cpp), renders checkerboards for intrinsics calibration and
# records frames to a folder (recorder.cpp, the one translation unit with OpenCV).
add_library(armlab_hil_camera
  src/camera_board.cpp
  src/camera_config.cpp
  src/camera_noise.cpp
  src/camera_objects.cpp
  src/camera_render.cpp
  src/camera_target.cpp
  src/checkerboard.cpp
  src/recorder.cpp
)
add_library(armlab::hil_camera ALIAS armlab_hil_camera)
target_include_directories(armlab_hil_camera PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armlab_hil_camera PUBLIC armlab::common armlab::workspace armlab::hil_world
                                        PRIVATE armlab::options spdlog::spdlog)
# The renderer draws the AprilTags from libapriltag's family (apriltag_to_image;
# image_u8_destroy lives in libapriltag-utils; both found in the top-level CMakeLists.txt).
target_link_libraries(armlab_hil_camera PRIVATE PkgConfig::ARMLAB_APRILTAG ${ARMLAB_APRILTAG_UTILS})
# Recorded frames: PNG files; the ground truth's JSON is written by armlab::workspace
# (armlab/common/recording.hpp).
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
target_include_directories(armlab_hil_camera SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(armlab_hil_camera PRIVATE ${OpenCV_LIBS})
