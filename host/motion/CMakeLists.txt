# armlab::host_motion: analytic inverse kinematics (Eigen, through armlab::kinematics), joint
# and Cartesian planning with the jerk-limited profile, pick and place (the arm's solids keep
# a move clear of a tower) and the teach-and-repeat recording's format (YAML).
add_library(armlab_host_motion src/ik.cpp src/planner.cpp src/profile.cpp src/pick_place.cpp
            src/teach_file.cpp)
add_library(armlab::host_motion ALIAS armlab_host_motion)
target_include_directories(armlab_host_motion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armlab_host_motion PUBLIC armlab::host_clients armlab::common armlab::kinematics
                      PRIVATE armlab::options armlab::proto armlab::workspace)
