// Shared setup of the physics tests: the shipped arm description and its dynamics, towers
// of cubes, and the arm's servos holding their goals through ServoDrive.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/hil/physics/dynamics_config.hpp"
#include "armlab/hil/physics/physics_world.hpp"
#include "armlab/hil/servo_drive.hpp"
#include "armlab/hil/scene.hpp"

namespace armlab::hil::physics::test {

struct Arm {
  ArmConfig config;
  DynamicsConfig dynamics;
};

inline Arm shipped_arm() {
  Arm a{load_arm_config(default_config_path()), {}};
  std::vector<std::string> names;
  for (const JointConfig& j : a.config.joints) names.push_back(j.name);
  a.dynamics = load_dynamics(a.config.source, names);
  return a;
}

inline Block cube_at(const Eigen::Vector3d& centre, double edge) {
  Block b;
  b.shape = Shape::kCube;
  b.size = edge;
  b.pose = Eigen::Isometry3d::Identity();
  b.pose.translation() = centre;
  return b;
}

// `count` cubes of `edge` [m] stacked from the board at (x, y), each shifted `step` [m]
// along world +x from the one below.
inline std::vector<Block> tower(std::size_t count, double edge, double x, double y, double step) {
  std::vector<Block> out;
  for (std::size_t i = 0; i < count; ++i) {
    out.push_back(cube_at(
        {x + step * static_cast<double>(i), y, edge / 2 + edge * static_cast<double>(i)}, edge));
    out.back().id = static_cast<int>(i) + 1;
  }
  return out;
}

// Every servo of the arm in position mode (Interbotix's gains: XM P 800, XL P 640 D 4000),
// holding `goals` [rad] per joint; the gripper's servo in PWM mode at `gripper_pwm`.
class ServoRig {
 public:
  ServoRig(const Arm& arm, std::vector<double> goals, double gripper_pwm = 0)
      : config_(arm.config), goals_(std::move(goals)), gripper_pwm_(gripper_pwm) {
    for (const ServoConfig& s : config_.servos) {
      const bool xm = s.model->has_current_sensing;
      const PositionGains gains = xm ? PositionGains{800, 0, 0} : PositionGains{640, 0, 4000};
      drives_.emplace_back(arm.dynamics.motor(std::string(s.model->name)), gains);
    }
    goals_.resize(config_.joints.size(), 0.0);
  }

  // Each servo's torque from its own view of the joint (reversed servos see -q), summed
  // per joint, then one world step of dt.
  void step(PhysicsWorld& world, double dt) {
    for (std::size_t j = 0; j < config_.joints.size(); ++j) world.set_joint_torque(j, 0.0);
    for (std::size_t k = 0; k < config_.servos.size(); ++k) {
      const ServoConfig& s = config_.servos[k];
      const auto j = static_cast<std::size_t>(config_.joint_index(s.joint));
      const double sign = s.reverse() ? -1.0 : 1.0;
      const double q = sign * world.joint_position(j), w = sign * world.joint_velocity(j);
      const double tau = s.operating_mode == dxl::OperatingMode::kPwm
                             ? drives_[k].step_pwm(gripper_pwm_, w, dt)
                             : drives_[k].step_position(sign * goals_[j], q, w, dt);
      world.add_joint_torque(j, sign * tau);
    }
    world.step(dt);
  }
  void run(PhysicsWorld& world, double seconds) {
    const double dt = world.timestep();
    for (int s = 0; s < static_cast<int>(seconds / dt + 0.5); ++s) step(world, dt);
  }

  [[nodiscard]] const ServoDrive& drive(std::size_t servo_index) const {
    return drives_[servo_index];
  }
  void set_goal(std::size_t joint, double goal) { goals_[joint] = goal; }
  void set_gripper_pwm(double pwm) { gripper_pwm_ = pwm; }

 private:
  ArmConfig config_;
  std::vector<double> goals_;
  double gripper_pwm_;
  std::vector<ServoDrive> drives_;
};

}  // namespace armlab::hil::physics::test
