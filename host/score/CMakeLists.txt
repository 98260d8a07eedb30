# armlab::host_score: contest scoring from the twin's ground truth (docs/contests.md): the
# final state of armlab-hil's WorldState judged by the rules. No OpenCV.
add_library(armlab_host_score src/score.cpp src/score_pieces.cpp src/score_line.cpp
            src/score_lines.cpp src/score_stacks.cpp src/score_report.cpp)
add_library(armlab::host_score ALIAS armlab_host_score)
target_include_directories(armlab_host_score PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armlab_host_score PUBLIC armlab::common armlab::workspace armlab::proto
                      PRIVATE armlab::options nlohmann_json::nlohmann_json)
