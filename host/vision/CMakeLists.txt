# armlab::host_vision: camera frame sources (the twin's stream over TCP, a recorded folder),
# the AprilTag + PnP extrinsic calibration, the checkerboard intrinsic calibration, the
# colour model and block detection (OpenCV, libapriltag; the board and camera model from
# armlab::workspace).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
add_library(armlab_host_vision src/frame_source.cpp src/calibration.cpp src/intrinsics.cpp
            src/detection.cpp src/detection_outline.cpp src/detection_sides.cpp
            src/detection_judge.cpp src/detection_seam.cpp src/detection_output.cpp src/colour_model.cpp
            src/colour_learning.cpp src/tag_detector.cpp src/tag_regions.cpp)
add_library(armlab::host_vision ALIAS armlab_host_vision)
target_include_directories(armlab_host_vision PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(armlab_host_vision SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(armlab_host_vision PUBLIC armlab::common armlab::workspace ${OpenCV_LIBS}
                      PRIVATE armlab::proto armlab::io armlab::options PkgConfig::ARMLAB_APRILTAG
                              nlohmann_json::nlohmann_json yaml-cpp Threads::Threads)
