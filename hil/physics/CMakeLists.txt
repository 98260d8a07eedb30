# armlab::hil_physics: the twin's physical world (MuJoCo rigid bodies and contacts) and the
# servos' firmware position loop and DC motor model that drive it. Not yet wired into the
# servo bus (armlab::hil); MuJoCo is linked here only, never into the controller.
# physics_world.cpp is the one translation unit that includes mujoco.h.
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
add_library(armlab_hil_physics
  src/dynamics_config.cpp
  src/mjcf.cpp
  src/mjcf_blocks.cpp
  src/physics_world.cpp
  src/servo_drive.cpp
)
add_library(armlab::hil_physics ALIAS armlab_hil_physics)
target_include_directories(armlab_hil_physics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armlab_hil_physics
  PUBLIC armlab::common armlab::kinematics armlab::workspace armlab::hil
  PRIVATE mujoco::mujoco armlab::options)
target_compile_features(armlab_hil_physics PUBLIC cxx_std_20)
