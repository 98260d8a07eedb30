#include "armlab/common/kinematics.hpp"

#include <cmath>

#include "armlab/common/error.hpp"

namespace armlab::kin {

namespace {

Eigen::Vector3d vec(const std::array<double, 3>& a) {
  return {a[0], a[1], a[2]};
}

// exp([S] theta) for a unit screw (Lynch & Park, Modern Robotics, eq. 3.88).
Eigen::Isometry3d screw_exp(const Screw& s, double theta) {
  const Eigen::Matrix3d w =
      (Eigen::Matrix3d() << 0, -s.w.z(), s.w.y(), s.w.z(), 0, -s.w.x(), -s.w.y(), s.w.x(), 0)
          .finished();
  const Eigen::Matrix3d r = Eigen::AngleAxisd(theta, s.w).toRotationMatrix();
  const Eigen::Matrix3d g = Eigen::Matrix3d::Identity() * theta + (1 - std::cos(theta)) * w +
                            (theta - std::sin(theta)) * w * w;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  t.translation() = g * s.v;
  return t;
}

Eigen::Isometry3d dh_transform(const DhRow& row, double q) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.rotate(Eigen::AngleAxisd(q + row.theta_offset, Eigen::Vector3d::UnitZ()));
  t.translate(Eigen::Vector3d(0, 0, row.d));
  t.translate(Eigen::Vector3d(row.a, 0, 0));
  t.rotate(Eigen::AngleAxisd(row.alpha, Eigen::Vector3d::UnitX()));
  return t;
}

bool near(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return (a - b).norm() < 1e-9;
}

}  // namespace

EulerZyz to_zyz(const Eigen::Matrix3d& r) noexcept {
  EulerZyz e;
  e.theta = std::atan2(std::hypot(r(0, 2), r(1, 2)), r(2, 2));
  if (std::abs(std::sin(e.theta)) < 1e-12) {
    // Gimbal lock: only phi + psi (theta = 0) or psi - phi (theta = pi) is defined; phi = 0.
    e.phi = 0;
    e.psi = r(2, 2) > 0 ? std::atan2(r(1, 0), r(0, 0)) : std::atan2(r(0, 1), r(1, 1));
    return e;
  }
  e.phi = std::atan2(r(1, 2), r(0, 2));
  e.psi = std::atan2(r(2, 1), -r(2, 0));
  return e;
}

RollPitchYaw to_rpy(const Eigen::Matrix3d& r) noexcept {
  RollPitchYaw e;
  e.pitch = std::atan2(-r(2, 0), std::hypot(r(0, 0), r(1, 0)));
  if (std::abs(std::cos(e.pitch)) < 1e-12) {
    e.yaw = 0;
    e.roll = std::atan2(-r(1, 2), r(1, 1));
    return e;
  }
  e.roll = std::atan2(r(2, 1), r(2, 2));
  e.yaw = std::atan2(r(1, 0), r(0, 0));
  return e;
}

Eigen::Matrix3d from_rpy(const RollPitchYaw& e) noexcept {
  return (Eigen::AngleAxisd(e.yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(e.pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(e.roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

ArmKinematics::ArmKinematics(const ArmConfig& config)
    : model_(config.kinematics.model), link_solids_(config.link_solids) {
  const auto& o = config.kinematics.joint_origins;
  if (o.size() != kArmJoints) {
    throw ConfigError("kinematics.joint_origins: expected " + std::to_string(kArmJoints) +
                      " joints, got " + std::to_string(o.size()));
  }
  for (std::size_t i = 0; i < kArmJoints; ++i) {
    const Eigen::Vector3d w = vec(o[i].axis).normalized();
    screws_[i] = {w, -w.cross(vec(o[i].position))};
  }
  m_.translation() = vec(config.kinematics.home_tool_position);

  // DH from the same geometry. The chain's shape, checked here: waist about +z through the
  // origin; shoulder, elbow, wrist_angle about +y; wrist_rotate about +x, in line with the
  // tool point.
  const Eigen::Vector3d p1 = vec(o[1].position), p2 = vec(o[2].position), p3 = vec(o[3].position),
                        p4 = vec(o[4].position), pt = vec(config.kinematics.home_tool_position);
  const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  if (!near(vec(o[0].axis), Eigen::Vector3d::UnitZ()) || !near(vec(o[1].axis), y) ||
      !near(vec(o[2].axis), y) || !near(vec(o[3].axis), y) ||
      !near(vec(o[4].axis), Eigen::Vector3d::UnitX()) ||
      std::abs(vec(o[0].position).head<2>().norm()) > 1e-9 || std::abs(p1.x()) > 1e-9 ||
      std::abs(p3.z() - p2.z()) > 1e-9 || std::abs(p4.z() - p3.z()) > 1e-9 ||
      std::abs(pt.z() - p4.z()) > 1e-9 || std::abs(pt.y()) > 1e-9) {
    throw ConfigError(
        "kinematics.joint_origins: not the RX200's shape (waist about z, "
        "shoulder/elbow/wrist_angle "
        "about y, a horizontal forearm and wrist_rotate about x in line with the tool point)");
  }
  geometry_ = {p1.z(), p2.x() - p1.x(), p2.z() - p1.z(), p3.x() - p2.x(), pt.x() - p3.x()};
  const double upper = std::hypot(geometry_.upper_forward, geometry_.upper_up);
  const double bend =
      std::atan2(geometry_.upper_up, geometry_.upper_forward);  // atan(4) for the RX200
  constexpr double kHalfPi = kPi / 2;
  dh_[0] = {0.0, geometry_.shoulder_height, 0.0, -kHalfPi};
  dh_[1] = {-bend, 0.0, upper, 0.0};
  dh_[2] = {bend, 0.0, geometry_.forearm, 0.0};
  dh_[3] = {-kHalfPi, 0.0, 0.0, -kHalfPi};
  dh_[4] = {0.0, geometry_.tool, 0.0, 0.0};
  // The DH end frame at home differs from the tool frame by a fixed rotation: find it.
  Eigen::Isometry3d home_dh = Eigen::Isometry3d::Identity();
  for (const DhRow& row : dh_) home_dh = home_dh * dh_transform(row, 0.0);
  dh_tool_ = home_dh.inverse() * m_;

  const Transform& wb = config.world_from_base;
  world_from_base_ = Eigen::Isometry3d::Identity();
  world_from_base_.translation() = vec(wb.translation);
  world_from_base_.linear() = from_rpy({wb.rpy[0], wb.rpy[1], wb.rpy[2]});
}

Eigen::Isometry3d ArmKinematics::fk_poe(const JointAngles& q) const noexcept {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < kArmJoints; ++i) t = t * screw_exp(screws_[i], q[i]);
  return t * m_;
}

std::array<Eigen::Isometry3d, kArmJoints + 1> ArmKinematics::link_frames(
    const JointAngles& q) const noexcept {
  std::array<Eigen::Isometry3d, kArmJoints + 1> frames;
  frames[0] = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < kArmJoints; ++i)
    frames[i + 1] = frames[i] * screw_exp(screws_[i], q[i]);
  return frames;
}

Eigen::Isometry3d ArmKinematics::fk_dh(const JointAngles& q) const noexcept {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < kArmJoints; ++i) t = t * dh_transform(dh_[i], q[i]);
  return t * dh_tool_;
}

Eigen::Isometry3d ArmKinematics::fk(const JointAngles& q) const noexcept {
  return model_ == "dh" ? fk_dh(q) : fk_poe(q);
}

Eigen::Isometry3d ArmKinematics::fk_world(const JointAngles& q) const noexcept {
  return world_from_base_ * fk(q);
}

}  // namespace armlab::kin
