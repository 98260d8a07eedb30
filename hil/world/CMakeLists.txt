# armlab::hil_world: the workspace twin. Scenes and their blocks (scene.cpp,
# contest_scenes.cpp); the physical world (MuJoCo rigid bodies and contacts: the model
# generated from the arm description, mjcf*.cpp, stepped in physics_world.cpp, the one
# translation unit that includes mujoco.h); the World the servo bus drives (world*.cpp) and
# what the ground truth adds to it (scene_tracker.cpp). MuJoCo is linked here only, never
# into the controller or the servo bus.
find_package(mujoco REQUIRED)
# Debian's libmujoco-dev 2.2.2 names /usr/include/libqhull_r/ among the target's include
# directories without depending on the package that has it; drop directories that are not
# there, which CMake otherwise refuses.
get_target_property(_mujoco_includes mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
set(_mujoco_present "")
foreach(_dir IN LISTS _mujoco_includes)
  if(EXISTS "${_dir}")
    list(APPEND _mujoco_present "${_dir}")
  endif()
endforeach()
set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_mujoco_present}")
add_library(armlab_hil_world
  src/contest_scenes.cpp
  src/dynamics_config.cpp
  src/mjcf.cpp
  src/mjcf_blocks.cpp
  src/physics_world.cpp
  src/scene.cpp
  src/scene_tracker.cpp
  src/world.cpp
  src/world_contact.cpp
  src/world_geometry.cpp
  src/world_ride.cpp
  src/world_settle.cpp
  src/world_topple.cpp
)
add_library(armlab::hil_world ALIAS armlab_hil_world)
target_include_directories(armlab_hil_world PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armlab_hil_world
  PUBLIC armlab::common armlab::kinematics armlab::workspace armlab::hil_bus
  PRIVATE mujoco::mujoco armlab::options spdlog::spdlog)
target_compile_features(armlab_hil_world PUBLIC cxx_std_20)
