#include "armlab/host/task/reach.hpp"

#include <cmath>
#include <optional>

#include "armlab/common/arm_solids.hpp"
#include "armlab/common/kinematics.hpp"
#include "armlab/host/motion/ik.hpp"
#include "armlab/host/motion/pick_place.hpp"
#include "armlab/host/motion/planner.hpp"

namespace armlab::host::task {

namespace {

// A joint solution for the tool point `distance` straight ahead of the base at height z,
// at `pitch`, or none.
std::optional<kin::JointAngles> solve(const InverseKinematics& ik, const kin::ArmKinematics& fk,
                                      double distance, double z, double pitch) {
  // Straight ahead of the base (the waist turns the same reach to any side).
  const Eigen::Vector3d world = fk.world_from_base() * Eigen::Vector3d(distance, 0, z);
  IkTarget t = world_to_base_target(fk, world, pitch, 0.0);
  t.fold_cube_symmetry = true;  // a cube: any pair of faces
  try {
    return ik.solve(t, kin::JointAngles{}).solutions.front().q;
  } catch (const Error&) {
    return std::nullopt;
  }
}

// Whether a link, the gripper or a finger at `q` runs into the stack under the place: a
// column of the stack's height, as wide as the cube at any yaw (its half diagonal), less
// `margin` all round.
bool hits_stack(const kin::ArmKinematics& fk, const kin::JointAngles& q, double size, double top,
                double distance, double margin) {
  Eigen::Isometry3d column = fk.world_from_base();
  column.translate(Eigen::Vector3d(distance, 0, top / 2));
  const double r = size / std::sqrt(2.0) - margin;
  const Eigen::Vector3d half(r, r, top / 2 - margin);
  if (half.z() <= 0) return false;
  for (const kin::Solid& solid : kin::arm_solids(fk, q, size / 2)) {
    if (kin::boxes_overlap(solid.pose, solid.half_extents, column, half)) return true;
  }
  return false;
}

// Whether the straight descent from `from` to the release point holds its branch all the way
// (CartesianPlanner::line, as the cell's places move).
bool line_works(const kin::ArmKinematics& fk, const CartesianPlanner& line,
                const kin::JointAngles& from, double distance, double z, double pitch) {
  const Eigen::Vector3d world = fk.world_from_base() * Eigen::Vector3d(distance, 0, z);
  IkTarget t = world_to_base_target(fk, world, pitch, 0.0);
  t.fold_cube_symmetry = true;
  try {
    (void)line.line(std::vector<double>(from.begin(), from.end()), t);
    return true;
  } catch (const Error&) {
    return false;
  }
}

}  // namespace

bool can_place_on(const ArmConfig& config, double size, double top, double distance,
                  const ReachOptions& o, double& pitch) {
  const kin::ArmKinematics fk(config);
  const InverseKinematics ik(config);
  const CartesianPlanner line(config);
  const double release = top + o.clearance + (1 - o.grasp_depth) * size;
  constexpr double kStep = 0.02;  // [rad]
  for (double p = kPi / 2; p >= o.min_pitch - 1e-9; p -= kStep) {
    const auto low = solve(ik, fk, distance, release, p);
    if (!low || hits_stack(fk, *low, size, top, distance, o.link_margin)) continue;
    const auto high = solve(ik, fk, distance, release + o.approach, p);
    if (!high || hits_stack(fk, *high, size, top, distance, o.link_margin)) continue;
    if (!line_works(fk, line, *high, distance, release, p)) continue;
    if (o.back_out > 0 && p < kPi / 2 - 1e-9 &&
        !line_works(fk, line, *low, distance - o.back_out, release, p))  // level, inward
      continue;
    pitch = p;
    return true;
  }
  return false;
}

StackBound highest_stack(const ArmConfig& config, double size, const ReachOptions& o) {
  StackBound best;
  best.size = size;
  for (double d = o.min_distance; d <= o.max_distance + 1e-9; d += 0.005) {
    // The tallest top here: stacks of n, growing while the next place works.
    double pitch = 0;
    int n = best.blocks;  // only taller than the best so far is of interest
    while (n < 200 && can_place_on(config, size, n * size, d, o, pitch)) ++n;
    // n - 1 cubes could be topped: a stack of n. Record where the last place worked.
    if (n > best.blocks && can_place_on(config, size, (n - 1) * size, d, o, pitch)) {
      best.blocks = n;
      best.top = n * size;
      best.distance = d;
      best.pitch = pitch;
    }
  }
  return best;
}

}  // namespace armlab::host::task
