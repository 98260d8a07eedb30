# armlab::host: the lab-PC side: the clients of armlab-controller and of armlab-hil's
# control interface, inverse kinematics, motion planning (joint moves, lines, pick and
# place); vision and the control station follow in later issues.
add_library(armlab_host src/controller_client.cpp src/host_clock.cpp src/hil_client.cpp src/pick_place.cpp src/planner.cpp src/profile.cpp)
# A servo's streamed health in words, which servo a name or ID means, and the check that a
# command line's numbers are finite.
target_sources(armlab_host PRIVATE src/servo_health.cpp src/servo_select.cpp src/finite_args.cpp)
add_library(armlab::host ALIAS armlab_host)
target_include_directories(armlab_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armlab_host PUBLIC armlab::common armlab::proto PRIVATE armlab::options Threads::Threads)
# The teach-and-repeat recording's format (YAML).
target_sources(armlab_host PRIVATE src/teach_file.cpp)
# Analytic inverse kinematics (Eigen, through armlab::kinematics).
target_sources(armlab_host PRIVATE src/ik.cpp)
target_link_libraries(armlab_host PUBLIC armlab::kinematics)
# The arm's solids, for the joint moves kept clear of a tower (pick_place.hpp KeepOut).
target_link_libraries(armlab_host PRIVATE armlab::workspace)

# Plots (OpenCV).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(armlab_host_plot src/plot.cpp)
add_library(armlab::host_plot ALIAS armlab_host_plot)
target_include_directories(armlab_host_plot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armlab_host_plot PUBLIC armlab::common PRIVATE ${OpenCV_LIBS} armlab::options)
target_include_directories(armlab_host_plot SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

find_package(nlohmann_json REQUIRED)
# Vision: camera frame sources (twin over TCP, recorded folder), the AprilTag + PnP
# extrinsic calibration, the checkerboard intrinsic calibration, block detection (OpenCV,
# libapriltag; the board and camera model from armlab::workspace).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
add_library(armlab_host_vision src/vision/frame_source.cpp src/vision/calibration.cpp src/vision/intrinsics.cpp
            src/vision/detection.cpp src/vision/detection_outline.cpp src/vision/detection_sides.cpp
            src/vision/detection_judge.cpp src/vision/detection_output.cpp src/vision/colour_model.cpp
            src/vision/colour_learning.cpp src/vision/tag_detector.cpp
            src/vision/tag_regions.cpp)
add_library(armlab::host_vision ALIAS armlab_host_vision)
target_include_directories(armlab_host_vision PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(armlab_host_vision SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(armlab_host_vision PUBLIC armlab::common armlab::workspace ${OpenCV_LIBS}
                      PRIVATE armlab::proto armlab::options PkgConfig::ARMLAB_APRILTAG nlohmann_json::nlohmann_json yaml-cpp Threads::Threads)

add_executable(armlab-host src/main.cpp src/commands/logging.cpp src/commands/arm_session.cpp src/commands/motion.cpp
               src/commands/health_output.cpp src/commands/recovery.cpp src/commands/teach.cpp src/commands/pick_place.cpp src/commands/world.cpp src/commands/contest.cpp src/commands/score.cpp src/commands/colour.cpp src/vision_commands.cpp
               src/intrinsics_command.cpp src/colour_command.cpp)
target_link_libraries(armlab-host PRIVATE armlab::host armlab::host_task_score armlab::host_plot armlab::host_vision armlab::kinematics armlab::proto armlab::options CLI11::CLI11
                      nlohmann_json::nlohmann_json yaml-cpp spdlog::spdlog)
# The clients of armlab-controller, armlab-hil's control interface and its camera stream.
target_link_libraries(armlab_host PRIVATE armlab::io armlab::auth spdlog::spdlog)
target_link_libraries(armlab_host_vision PRIVATE armlab::io)

# The task layer (host/src/task): the world model tracked from detections, a plan per
# contest, the cell (arm + camera + detector) and the sequencer that runs a plan on it with
# verification and recovery.
add_library(armlab_host_task src/task/world_model.cpp src/task/finger_room.cpp src/task/contest_plan.cpp
            src/task/plan_sort.cpp src/task/plan_stacks.cpp src/task/plan_line.cpp src/task/cell.cpp
            src/task/sequencer.cpp src/task/click.cpp src/task/reach.cpp src/task/tower.cpp)
add_library(armlab::host_task ALIAS armlab_host_task)
target_include_directories(armlab_host_task PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armlab_host_task PUBLIC armlab::host armlab::host_vision armlab::common
                      PRIVATE armlab::proto armlab::options armlab::io spdlog::spdlog nlohmann_json::nlohmann_json)
target_link_libraries(armlab-host PRIVATE armlab::host_task armlab::auth)
target_link_libraries(armlab_host_task PRIVATE armlab::host_task_score)

# Contest scoring from the twin's ground truth (task/score.hpp; docs/contests.md): the final
# state of armlab-hil's WorldState judged by the rules. No OpenCV.
add_library(armlab_host_task_score src/task/score.cpp src/task/score_pieces.cpp src/task/score_line.cpp
            src/task/score_lines.cpp src/task/score_stacks.cpp src/task/score_report.cpp)
add_library(armlab::host_task_score ALIAS armlab_host_task_score)
target_include_directories(armlab_host_task_score PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armlab_host_task_score PUBLIC armlab::common armlab::workspace armlab::proto
                      PRIVATE armlab::options nlohmann_json::nlohmann_json)

# The control station (host/src/station, host/web): armlab-host station serves the page and
# its API over HTTP (cpp-httplib, Debian's compiled library). The page's files and the npm
# packages it uses (uPlot; scripts/setup installs them into host/web/node_modules) are built
# into the binary.
# GLOBAL: code that includes httplib.h must see the same -DCPPHTTPLIB_*_SUPPORT flags that
# the library was built with (they change its classes' layout); the tests link it too.
pkg_check_modules(ARMLAB_HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
set(_web ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(ARMLAB_STATION_ASSETS
    "/index.html=${_web}/index.html"
    "/station.js=${_web}/station.js"
    "/station.css=${_web}/station.css"
    "/uPlot.iife.min.js=${_web}/node_modules/uplot/dist/uPlot.iife.min.js"
    "/uPlot.min.css=${_web}/node_modules/uplot/dist/uPlot.min.css")
set(_asset_files "")
foreach(_a IN LISTS ARMLAB_STATION_ASSETS)
  string(REGEX REPLACE "^[^=]*=" "" _f "${_a}")
  list(APPEND _asset_files "${_f}")
endforeach()
set(_assets_cpp ${CMAKE_CURRENT_BINARY_DIR}/station_assets.cpp)
string(REPLACE ";" "|" _assets_arg "${ARMLAB_STATION_ASSETS}")
add_custom_command(OUTPUT ${_assets_cpp}
                   COMMAND ${CMAKE_COMMAND} -DOUTPUT=${_assets_cpp} "-DASSETS=${_assets_arg}"
                           -P ${PROJECT_SOURCE_DIR}/cmake/embed_assets.cmake
                   DEPENDS ${_asset_files} ${PROJECT_SOURCE_DIR}/cmake/embed_assets.cmake
                   COMMENT "Building the station's page into the binary" VERBATIM)
add_library(armlab_host_station src/station/station.cpp src/station/views.cpp src/station/jobs.cpp
            src/station/http.cpp ${_assets_cpp})
add_library(armlab::host_station ALIAS armlab_host_station)
target_include_directories(armlab_host_station PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/station)
target_link_libraries(armlab_host_station PUBLIC armlab::host armlab::common
                      PRIVATE armlab::host_task armlab::host_task_score armlab::host_vision armlab::kinematics
                              armlab::proto armlab::options PkgConfig::ARMLAB_HTTPLIB
                              nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads)
target_sources(armlab-host PRIVATE src/commands/station.cpp)
target_link_libraries(armlab-host PRIVATE armlab::host_station)
