// The physics twin's description of the arm's mass, friction and motors and of the blocks'
// material: the `dynamics:` section of config/rx200.yaml (facts: RX200_DYNAMICS.md).
//
// load_dynamics() / parse_dynamics() read and validate it; every problem is a ConfigError
// naming the file, the field path and the value, e.g. "rx200.yaml: dynamics.links.wrist_link.
// mass: -1 is outside 1e-06..100".
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "armlab/hil/servo_drive.hpp"  // MotorModel

namespace armlab::hil::physics {

// One URDF link's inertial. `com` [m] in the link's frame; `inertia` (ixx, iyy, izz) and
// `products` (ixy, ixz, iyz) [kg m^2] about the centre of mass in the inertial frame, which
// DynamicsConfig::inertial_rpy turns from the link frame. `origin` [m]: for a part fixed to
// a moving link (horn, bar, fingers), where its frame sits in that link's frame.
struct LinkInertial {
  std::string name;  // URDF link name, e.g. "forearm_link"
  double mass = 0;   // [kg]
  std::array<double, 3> com{};
  std::array<double, 3> inertia{};
  std::array<double, 3> products{};
  std::array<double, 3> origin{};
};

// A joint's passive dynamics in MuJoCo's terms: armature (reflected rotor inertia) [kg m^2],
// dry friction (frictionloss) [N m], viscous damping [N m s/rad]; for the fingers' slides
// [kg], [N], [N s/m].
struct JointDynamics {
  std::string joint;
  double armature = 0;
  double friction = 0;
  double damping = 0;
};

// Wood blocks: density [kg/m^3]; friction: sliding [-], torsional [m], rolling [m].
struct BlockMaterial {
  double density = 650;
  double friction = 0.5;
  double torsional = 0.005;
  double rolling = 0.0001;
};

struct DynamicsConfig {
  double timestep = 0.001;               // [s]
  double contact_time_constant = 0.002;  // [s] MuJoCo solref[0], damping ratio 1
  std::array<double, 3> contact_impedance{0.95, 0.99, 0.0005};  // MuJoCo solimp [-, -, m]
  bool elliptic_cones = false;                                  // pyramidal when false
  double impratio = 1;                                          // [-] elliptic cones only
  int noslip_iterations = 0;
  std::array<double, 3> inertial_rpy{};  // [rad] of every link's inertial frame
  std::vector<LinkInertial> links;
  std::vector<JointDynamics> joints;  // one per ArmConfig joint, gripper (the horn) included
  JointDynamics fingers;
  std::vector<MotorModel> motors;
  BlockMaterial blocks;
  double board_friction = 0.5;  // [-]
  double pad_friction = 1.0;    // [-]

  // Throw ConfigError naming the missing entry.
  [[nodiscard]] const LinkInertial& link(const std::string& name) const;
  [[nodiscard]] const JointDynamics& joint(const std::string& name) const;
  [[nodiscard]] const MotorModel& motor(const std::string& model) const;
};

// The URDF links the twin needs, in this order of the `links` mapping's keys.
inline constexpr std::array<const char*, 9> kDynamicsLinks{
    "base_link",    "shoulder_link",     "upper_arm_link",   "forearm_link", "wrist_link",
    "gripper_link", "gripper_prop_link", "gripper_bar_link", "finger_link"};

// Reads the `dynamics:` section of an arm description file. `joint_names`: the arm's
// joints (ArmConfig::joints), each of which must have a `dynamics.joints` entry.
[[nodiscard]] DynamicsConfig load_dynamics(const std::filesystem::path& path,
                                           const std::vector<std::string>& joint_names);
[[nodiscard]] DynamicsConfig parse_dynamics(const std::string& yaml_text,
                                            const std::string& source_name,
                                            const std::vector<std::string>& joint_names);

}  // namespace armlab::hil::physics
