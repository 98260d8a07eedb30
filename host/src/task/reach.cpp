#include "armlab/host/task/reach.hpp"

#include <cmath>

#include "armlab/common/kinematics.hpp"
#include "armlab/host/ik.hpp"
#include "armlab/host/pick_place.hpp"

namespace armlab::host::task {

namespace {

bool reachable(const InverseKinematics& ik, const kin::ArmKinematics& fk, double distance, double z,
               double pitch) {
  // Straight ahead of the base (the waist turns the same reach to any side).
  const Eigen::Vector3d base_point(distance, 0, z);
  const Eigen::Vector3d world = fk.world_from_base() * base_point;
  IkTarget t = world_to_base_target(fk, world, pitch, 0.0);
  t.fold_cube_symmetry = true;  // a cube: any pair of faces
  try {
    (void)ik.solve(t, kin::JointAngles{});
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
  const double release = top + o.clearance + (1 - o.grasp_depth) * size;
  constexpr double kStep = 0.02;  // [rad]
  for (double p = kPi / 2; p >= o.min_pitch - 1e-9; p -= kStep) {
    if (reachable(ik, fk, distance, release, p) &&
        reachable(ik, fk, distance, release + o.approach, p)) {
      pitch = p;
      return true;
    }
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
