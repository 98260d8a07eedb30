#include "armlab/common/arm_solids.hpp"

#include <cmath>

namespace armlab::kin {

namespace {

// The frame of a box along the segment a -> b in the base frame's x-z plane: centred on
// the segment, its x along it, its y the base's y.
Eigen::Isometry3d along(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d d = b - a;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = 0.5 * (a + b);
  t.linear() =
      Eigen::AngleAxisd(-std::atan2(d.z(), d.x()), Eigen::Vector3d::UnitY()).toRotationMatrix();
  return t;
}

Eigen::Isometry3d at(const Eigen::Vector3d& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = p;
  return t;
}

// A screw axis's point nearest the base origin (w x v, for v = -w x q).
Eigen::Vector3d axis_point(const Screw& s) {
  return s.w.cross(s.v);
}

}  // namespace

std::vector<Solid> arm_solids(const ArmKinematics& kinematics, const JointAngles& q,
                              double finger_offset) {
  using Part = Solid::Part;
  const LinkSolidsConfig& c = kinematics.link_solids();
  const auto& screws = kinematics.screws();
  // Joint points at home (base frame).
  const Eigen::Vector3d shoulder = axis_point(screws[1]);
  const Eigen::Vector3d elbow = axis_point(screws[2]);
  const Eigen::Vector3d wrist = axis_point(screws[3]);
  const Eigen::Vector3d tool = kinematics.home().translation();
  const double waist_z = shoulder.z() - c.base_top_below_shoulder;
  const double shoulder_top = shoulder.z() + c.shoulder_top_above_axis;
  // Along the forearm's axis at home: the wrist servos, then the gripper body up to the
  // fingers' roots.
  const Eigen::Vector3d forward = (tool - wrist).normalized();
  const Eigen::Vector3d wrist_start = wrist - c.wrist_behind_axis * forward;
  const Eigen::Vector3d wrist_end = wrist + c.wrist_past_axis * forward;
  const Eigen::Vector3d finger_root = tool - c.finger_length * forward;

  const auto link = kinematics.link_frames(q);
  const Eigen::Isometry3d& wb = kinematics.world_from_base();
  std::vector<Solid> out;
  out.reserve(kArmSolids);
  const auto add = [&](std::size_t frame, const Eigen::Isometry3d& home_pose,
                       const Eigen::Vector3d& half, Part part) {
    out.push_back({wb * link[frame] * home_pose, half, part});
  };
  add(0, at({0, 0, waist_z / 2}), {c.base_half_x, c.base_half_y, waist_z / 2}, Part::kServo);
  add(1, at({0, 0, (waist_z + shoulder_top) / 2}),
      {c.shoulder_half_x, c.shoulder_half_y, (shoulder_top - waist_z) / 2}, Part::kServo);
  add(2, along(shoulder, elbow),
      {(elbow - shoulder).norm() / 2 + c.upper_arm_overhang, c.upper_arm_half_y,
       c.upper_arm_half_z},
      Part::kLink);
  add(3, along(elbow, wrist),
      {(wrist - elbow).norm() / 2 + c.forearm_overhang, c.forearm_half_y, c.forearm_half_z},
      Part::kLink);
  add(4, along(wrist_start, wrist_end),
      {(wrist_end - wrist_start).norm() / 2, c.wrist_half_y, c.wrist_half_z}, Part::kServo);
  add(5, along(wrist_end, finger_root),
      {(finger_root - wrist_end).norm() / 2, c.gripper_half_y, c.gripper_half_z}, Part::kLink);
  // Fingers: inner faces finger_offset either side of the tool's x-z plane.
  const double half_thickness = c.finger_thickness / 2;
  const Eigen::Vector3d side = Eigen::Vector3d::UnitY() * (finger_offset + half_thickness);
  const Eigen::Vector3d finger_half{c.finger_length / 2, half_thickness, c.finger_height / 2};
  add(5, along(finger_root, tool) * at(side), finger_half, Part::kFinger);
  add(5, along(finger_root, tool) * at(-side), finger_half, Part::kFinger);
  return out;
}

bool boxes_overlap(const Eigen::Isometry3d& a, const Eigen::Vector3d& a_half,
                   const Eigen::Isometry3d& b, const Eigen::Vector3d& b_half) {
  const Eigen::Matrix3d ra = a.linear(), rb = b.linear();
  const Eigen::Vector3d d = b.translation() - a.translation();
  const auto separated = [&](const Eigen::Vector3d& n) {
    if (n.squaredNorm() < 1e-12) return false;  // parallel edges: covered by the faces
    double r = 0;
    for (int k = 0; k < 3; ++k) {
      r += a_half[k] * std::abs(n.dot(ra.col(k))) + b_half[k] * std::abs(n.dot(rb.col(k)));
    }
    return std::abs(d.dot(n)) > r;
  };
  for (int k = 0; k < 3; ++k) {
    if (separated(ra.col(k)) || separated(rb.col(k))) return false;
  }
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      if (separated(ra.col(i).cross(rb.col(k)))) return false;
    }
  }
  return true;
}

}  // namespace armlab::kin
