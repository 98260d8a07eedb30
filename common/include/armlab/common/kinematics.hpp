// Forward kinematics of the arm from the arm description, in both parameterisations the
// course uses: product of exponentials (screw axes from the URDF joint origins) and
// Denavit-Hartenberg (standard convention, derived from the same geometry so the two
// agree). Library armlab::kinematics (Eigen); the controller does not link it.
//
// Frames: base (x forward, z up) at the waist axis on the board; world = world_from_base *
// base (armlab: Rz(+90 deg), +x right, +y over the board). Tool frame: at the configured
// tool point between the fingertips, x along the gripper (forward at home), z up at home.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <span>
#include <string>

#include "armlab/common/arm_config.hpp"

namespace armlab::kin {

inline constexpr std::size_t kArmJoints = 5;
using JointAngles =
    std::array<double, kArmJoints>;  // [rad] waist, shoulder, elbow, wrist_angle, wrist_rotate

// The first kArmJoints values of `v` as joint angles; missing ones are 0 [rad].
[[nodiscard]] inline JointAngles to_joint_angles(std::span<const double> v) noexcept {
  JointAngles q{};
  for (std::size_t j = 0; j < q.size() && j < v.size(); ++j) q[j] = v[j];
  return q;
}

// One standard DH row: T = Rz(theta + theta_offset) * Tz(d) * Tx(a) * Rx(alpha).
struct DhRow {
  double theta_offset = 0;  // [rad]
  double d = 0;             // [m]
  double a = 0;             // [m]
  double alpha = 0;         // [rad]
};

// A screw axis in the base frame at home: angular part w (unit), linear part v = -w x q.
struct Screw {
  Eigen::Vector3d w;
  Eigen::Vector3d v;
};

// Euler angles as the course reports them: R = Rz(phi) * Ry(theta) * Rz(psi).
struct EulerZyz {
  double phi = 0, theta = 0, psi = 0;  // [rad]
};
// R = Rz(yaw) * Ry(pitch) * Rx(roll).
struct RollPitchYaw {
  double roll = 0, pitch = 0, yaw = 0;  // [rad]
};

[[nodiscard]] EulerZyz to_zyz(const Eigen::Matrix3d& r) noexcept;
[[nodiscard]] RollPitchYaw to_rpy(const Eigen::Matrix3d& r) noexcept;
[[nodiscard]] Eigen::Matrix3d from_rpy(const RollPitchYaw& rpy) noexcept;

class ArmKinematics {
 public:
  // Throws ConfigError when the description's joint origins do not make a chain the DH
  // derivation understands (waist about z; shoulder, elbow, wrist_angle about a common
  // horizontal axis; wrist_rotate along the forearm).
  explicit ArmKinematics(const ArmConfig& config);

  // Tool pose in the base frame.
  [[nodiscard]] Eigen::Isometry3d fk_poe(const JointAngles& q) const noexcept;
  [[nodiscard]] Eigen::Isometry3d fk_dh(const JointAngles& q) const noexcept;
  // The configured model (kinematics.model), in the base or the world frame.
  [[nodiscard]] Eigen::Isometry3d fk(const JointAngles& q) const noexcept;
  [[nodiscard]] Eigen::Isometry3d fk_world(const JointAngles& q) const noexcept;

  // The moving frames of the chain in the base frame: frames[0] = identity (the base),
  // frames[i] = exp([S1] q1) ... exp([Si] qi), which carries link i's home placement to its
  // place at q (link i turns with joint i).
  [[nodiscard]] std::array<Eigen::Isometry3d, kArmJoints + 1> link_frames(
      const JointAngles& q) const noexcept;
  // The links' box sizes from the description (arm_solids.hpp).
  [[nodiscard]] const LinkSolidsConfig& link_solids() const noexcept { return link_solids_; }

  [[nodiscard]] const Eigen::Isometry3d& world_from_base() const noexcept {
    return world_from_base_;
  }
  [[nodiscard]] const std::array<DhRow, kArmJoints>& dh() const noexcept { return dh_; }
  [[nodiscard]] const std::array<Screw, kArmJoints>& screws() const noexcept { return screws_; }
  [[nodiscard]] const Eigen::Isometry3d& home() const noexcept { return m_; }
  [[nodiscard]] const std::string& model() const noexcept { return model_; }

  // Geometry the analytic IK uses [m]: shoulder height above the base, the upper arm's
  // two legs (forward and up at home, shoulder to elbow), forearm (elbow to wrist_angle
  // axis), and the tool's distance past the wrist_angle axis.
  struct Geometry {
    double shoulder_height, upper_forward, upper_up, forearm, tool;
  };
  [[nodiscard]] const Geometry& geometry() const noexcept { return geometry_; }

 private:
  std::string model_;
  std::array<Screw, kArmJoints> screws_{};
  Eigen::Isometry3d m_ = Eigen::Isometry3d::Identity();
  std::array<DhRow, kArmJoints> dh_{};
  Eigen::Isometry3d dh_tool_ = Eigen::Isometry3d::Identity();  // DH end frame -> tool frame
  Eigen::Isometry3d world_from_base_ = Eigen::Isometry3d::Identity();
  Geometry geometry_{};
  LinkSolidsConfig link_solids_{};
};

}  // namespace armlab::kin
