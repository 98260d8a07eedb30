// Room for the open pads beside a block: the gripper comes down open, each finger a slab
// beside the block along the closing direction, and a neighbour standing where a finger
// comes down is knocked (or stops the descent). For a cube either pair of faces can be held;
// this says which pairs have room, judged against the world model's blocks as squares at
// their yaw.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/host/task/world_model.hpp"

namespace armlab::host::task {

struct FingerShape {
  double inner = 0.033;      // [m] the open pads' inner faces from the centre
  double thickness = 0.010;  // [m] a finger behind its pad
  double width = 0.024;      // [m] across the closing direction
  double margin = 0.003;     // [m] kept from a neighbour
};
// The open fingers of `config`'s gripper.
[[nodiscard]] FingerShape finger_shape(const ArmConfig& config);

// The ids of the model's blocks (but `ignore`) the open fingers would touch, coming down
// over (xy, yaw) to the height `grasp_z` (as finger_collisions counts them).
[[nodiscard]] std::vector<int> finger_hits(const WorldModel& model, const FingerShape& fingers,
                                           const Eigen::Vector2d& xy, double yaw, double grasp_z,
                                           int ignore = -1);

// How many of the model's blocks (but `ignore`) the open fingers would touch, coming down
// over (xy, yaw) to the height `grasp_z` [m] (the tool point: blocks whose top is under it
// are passed over). `yaw`: the world yaw of the faces the pads close on.
[[nodiscard]] int finger_collisions(const WorldModel& model, const FingerShape& fingers,
                                    const Eigen::Vector2d& xy, double yaw, double grasp_z,
                                    int ignore = -1);

// Of the two pairs of faces of a cube at `yaw`, one with room, the given one first. The
// choice is written into `either_pair`/`yaw` of a pick or place: both free, either may be
// held (the wrist moves least); only one, that one; none: false.
[[nodiscard]] bool choose_pair(const WorldModel& model, const FingerShape& fingers,
                               const Eigen::Vector2d& xy, double grasp_z, int ignore, double& yaw,
                               bool& either_pair);

}  // namespace armlab::host::task
