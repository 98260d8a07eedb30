# armlab::host_task: the world model tracked from detections, a plan per contest, the cell
# (arm + camera + detector), the sequencer that runs a plan on it with verification and
# recovery, click to grab / drop, the arm's reach and stack bound.
add_library(armlab_host_task src/world_model.cpp src/finger_room.cpp src/contest_plan.cpp
            src/plan_sort.cpp src/plan_stacks.cpp src/plan_line.cpp src/cell.cpp
            src/sequencer.cpp src/click.cpp src/reach.cpp src/tower.cpp)
add_library(armlab::host_task ALIAS armlab_host_task)
target_include_directories(armlab_host_task PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armlab_host_task PUBLIC armlab::host_motion armlab::host_vision armlab::host_clients armlab::common
                      PRIVATE armlab::host_score armlab::proto armlab::options armlab::io armlab::workspace
                              spdlog::spdlog nlohmann_json::nlohmann_json)
