// The twin's physical world: the arm, the board and the blocks as MuJoCo rigid bodies with
// contacts and friction (model from generate_mjcf, mjcf.hpp). The servos' drives apply
// torques to the joints; everything else (gravity sag, grasps held by friction alone, stacks
// standing or falling) is the simulation's.
//
// Contract:
// - Constructed from the arm description, its dynamics and a scene's blocks (their poses are
//   the start; a block set down a little high drops onto what is below). The arm starts at
//   the joint angles given (default all zero: home), at rest, the horn at 0 and the fingers
//   where the linkage puts them. Throws ConfigError when MuJoCo refuses the model (its
//   message included).
// - set_joint_torque(j, tau) sets the torque [N m] on joint j (ArmConfig::joints order, the
//   gripper last: the horn) until changed; callers add the torques of several servos on one
//   joint (the shoulder's two) themselves. add_joint_torque adds to it.
// - step(dt) advances by dt rounded to whole timesteps (the remainder carries over to the next
//   call, so many short steps keep time exactly); time() is the simulated time [s].
// - Readings are of the state after the last step: joint positions [rad] and velocities
//   [rad/s], each finger's offset from the centre plane [m] (to the finger, not its pad),
//   each block's full 6-DoF pose (world_from_body, body frame as scene.hpp's Block), and the
//   contacts with their forces.
// - Not thread-safe; one thread steps and reads. Move-only.
// - contact_overflows() counts steps in which MuJoCo's contact buffer was full (contacts were
//   dropped): never expected with the sized buffers.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/workspace.hpp"
#include "armlab/hil/physics/dynamics_config.hpp"
#include "armlab/hil/scene.hpp"

namespace armlab::hil::physics {

// What one side of a contact is.
struct Toucher {
  enum class Kind : std::uint8_t { kBoard, kFloor, kBlock, kArm, kLeftPad, kRightPad };
  Kind kind = Kind::kBoard;
  int block = -1;  // index into the blocks for kBlock, else -1
};

// One contact point: the force [N] that `a` exerts on `b` there (world frame), its normal
// part [N] (>= 0: pushing apart) and where it acts [m].
struct ContactForce {
  Toucher a, b;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  double normal = 0;
};

class PhysicsWorld {
 public:
  enum class Finger : std::uint8_t { kLeft, kRight };

  PhysicsWorld(const ArmConfig& config, const DynamicsConfig& dynamics,
               const std::vector<Block>& blocks, const workspace::Board& board = {},
               const std::vector<double>& start_angles = {});
  ~PhysicsWorld();
  PhysicsWorld(PhysicsWorld&&) noexcept;
  PhysicsWorld& operator=(PhysicsWorld&&) noexcept;
  PhysicsWorld(const PhysicsWorld&) = delete;
  PhysicsWorld& operator=(const PhysicsWorld&) = delete;

  void set_joint_torque(std::size_t joint, double torque) noexcept;
  void add_joint_torque(std::size_t joint, double torque) noexcept;
  void step(double dt) noexcept;
  [[nodiscard]] double time() const noexcept;
  [[nodiscard]] double timestep() const noexcept;

  [[nodiscard]] std::size_t joint_count() const noexcept;  // ArmConfig::joints.size()
  [[nodiscard]] double joint_position(std::size_t joint) const noexcept;
  [[nodiscard]] double joint_velocity(std::size_t joint) const noexcept;
  [[nodiscard]] double finger_offset(Finger finger) const noexcept;

  [[nodiscard]] std::size_t block_count() const noexcept;
  [[nodiscard]] Eigen::Isometry3d block_pose(std::size_t block) const noexcept;
  // The scene's blocks with their present poses.
  [[nodiscard]] std::vector<Block> blocks() const;
  [[nodiscard]] std::vector<ContactForce> contacts() const;
  // Sum of the normal forces [N] the pad of `finger` presses on blocks with.
  [[nodiscard]] double pad_force(Finger finger) const;

  // Test and tooling hooks: move a block (at rest) or the arm's joints (at rest).
  void set_block_pose(std::size_t block, const Eigen::Isometry3d& pose) noexcept;
  void set_joint_position(std::size_t joint, double angle) noexcept;

  [[nodiscard]] std::uint64_t contact_overflows() const noexcept;
  [[nodiscard]] const std::string& mjcf() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armlab::hil::physics
