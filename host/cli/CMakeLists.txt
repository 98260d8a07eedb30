# armlab-host, the lab PC's command line: armlab::host_cli holds its commands (one file per
# group, registered in registry.hpp), their output and the plots (OpenCV); src/main.cpp
# is the thin main.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(armlab_host_cli src/logging.cpp src/arm_session.cpp src/motion.cpp src/health_output.cpp
            src/recovery.cpp src/teach.cpp src/pick_place.cpp src/world.cpp src/contest.cpp
            src/score.cpp src/colour.cpp src/station.cpp src/vision_commands.cpp
            src/intrinsics_command.cpp src/colour_command.cpp src/finite_args.cpp src/plot.cpp)
add_library(armlab::host_cli ALIAS armlab_host_cli)
target_include_directories(armlab_host_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(armlab_host_cli SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(armlab_host_cli PUBLIC armlab::host_station armlab::host_ops armlab::host_task armlab::host_score
                              armlab::host_vision armlab::host_motion armlab::host_clients armlab::common
                              CLI11::CLI11
                      PRIVATE armlab::kinematics armlab::workspace armlab::proto armlab::auth armlab::options ${OpenCV_LIBS}
                              nlohmann_json::nlohmann_json yaml-cpp spdlog::spdlog)
add_executable(armlab-host src/main.cpp)
target_include_directories(armlab-host PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(armlab-host PRIVATE armlab::host_cli armlab::options CLI11::CLI11 spdlog::spdlog)
# build/host/armlab-host, where the scripts, the tests and the README find it.
set_target_properties(armlab-host PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/host)
