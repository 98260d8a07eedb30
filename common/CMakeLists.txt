# armlab::common: I/O-free code shared by controller, hil and host: the arm description,
# the Dynamixel Protocol 2.0 codec and control tables, stream framing, errors.
add_library(armlab_common
  src/arm_config.cpp
  src/config_dir.cpp
  src/contests.cpp
  src/control_table.cpp
  src/endpoint.cpp
  src/error.cpp
  src/framing.cpp
  src/packet.cpp
  src/parser.cpp
  src/protocol.cpp
  src/text.cpp
  src/yaml_reader.cpp
)
add_library(armlab::common ALIAS armlab_common)
target_include_directories(armlab_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(armlab_common PRIVATE ARMLAB_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
target_link_libraries(armlab_common PUBLIC yaml-cpp PRIVATE armlab::options)
target_compile_features(armlab_common PUBLIC cxx_std_20)

# armlab::auth: the controller's challenge-response authentication (HMAC-SHA256 over a
# nonce, OpenSSL's libcrypto) and its token files, for the controller and its clients.
add_library(armlab_auth src/auth.cpp)
add_library(armlab::auth ALIAS armlab_auth)
target_link_libraries(armlab_auth PUBLIC armlab::common PRIVATE OpenSSL::Crypto armlab::options)

# The controller-only build (ARMLAB_COMPONENTS=controller) stops here: no Eigen.
if(NOT ARMLAB_COMPONENTS STREQUAL "all")
  return()
endif()

# armlab::kinematics: forward kinematics (Eigen). Separate so the controller stays free of Eigen.
find_package(Eigen3 REQUIRED NO_MODULE)
add_library(armlab_kinematics src/kinematics.cpp)
add_library(armlab::kinematics ALIAS armlab_kinematics)
target_link_libraries(armlab_kinematics PUBLIC armlab::common Eigen3::Eigen PRIVATE armlab::options)

# armlab::workspace: what the twin and the lab PC share about the world: the board and the
# objects' vocabulary (workspace.hpp), the camera model (camera_model.hpp), the arm's link
# solids (arm_solids.hpp) and the recorded camera folder's format (recording.hpp: the file
# names and the frame JSON that armlab-hil --record writes and the host reads; the PNGs are
# encoded where OpenCV is). Eigen and, privately, nlohmann-json (the controller links neither);
# no I/O beyond reading the board's YAML and a recorded frame's JSON.
find_package(nlohmann_json REQUIRED)
add_library(armlab_workspace src/workspace.cpp src/camera_model.cpp src/arm_solids.cpp
            src/contest_geometry.cpp src/recording.cpp src/recording_read.cpp)
add_library(armlab::workspace ALIAS armlab_workspace)
target_link_libraries(armlab_workspace PUBLIC armlab::kinematics
                      PRIVATE armlab::options nlohmann_json::nlohmann_json)
