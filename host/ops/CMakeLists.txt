# armlab::host_ops: the operations the command line and the station both run, each once:
# the arm session, moves (joints, pose, line), teach and repeat, pick and place, click to
# grab/drop and the contests. Each waits on the host clock (so it runs in lockstep), hears
# a cancel flag and tells its progress, and returns a result both front ends render.
add_library(armlab_host_ops src/session.cpp src/move.cpp src/teach.cpp src/pick_place.cpp
            src/cell_ops.cpp)
add_library(armlab::host_ops ALIAS armlab_host_ops)
target_include_directories(armlab_host_ops PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armlab_host_ops PUBLIC armlab::host_task armlab::host_score armlab::host_vision
                              armlab::host_motion armlab::host_clients armlab::common
                              nlohmann_json::nlohmann_json
                      PRIVATE armlab::kinematics armlab::proto armlab::options armlab::workspace
                              spdlog::spdlog)
