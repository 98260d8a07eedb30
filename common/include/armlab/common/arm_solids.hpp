// The arm's links as boxes in the world frame, for whoever needs the arm's volume: the
// twin's camera draws them, the host's detector masks them out of the image. Sizes come
// from the arm description (link_solids in config/rx200.yaml); placements from the one
// ArmKinematics: each box's home placement moved by its link's frame (link_frames).
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "armlab/common/kinematics.hpp"

namespace armlab::kin {

struct Solid {
  enum class Part : std::uint8_t { kServo, kLink, kFinger };  // what it is made of
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();     // world_from_solid, box centre
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();     // [m] along the solid's axes
  Part part = Part::kLink;
};

// The solids in this order: base, shoulder bracket, upper arm, forearm, wrist (the
// wrist_angle and wrist_rotate servos), gripper body and the two fingers (last; the one
// toward the tool's +y first). `finger_offset` [m]: each finger's inner face from the tool's
// centre plane (ArmConfig::finger_offset, less the pad when the pads are not drawn apart).
inline constexpr std::size_t kArmSolids = 8;
[[nodiscard]] std::vector<Solid> arm_solids(const ArmKinematics& kinematics, const JointAngles& q,
                                            double finger_offset);

// Whether two oriented boxes (world_from_box at the centre, half extents [m]) overlap: the
// separating axis test over the 3 + 3 face normals and the 9 edge products.
[[nodiscard]] bool boxes_overlap(const Eigen::Isometry3d& a, const Eigen::Vector3d& a_half,
                                 const Eigen::Isometry3d& b, const Eigen::Vector3d& b_half);

}  // namespace armlab::kin
