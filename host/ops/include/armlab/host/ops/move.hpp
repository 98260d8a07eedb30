// The arm's moves, each planned from the setpoint the controller holds (so the first
// segment has no offset to make up), sent as one trajectory and awaited to its result:
//   move_joints  to joint angles, in the shortest time the limits allow (or stretched to a
//                duration given)
//   move_pose    to a tool pose in the world frame, through the IK's best solution
//   move_line    the tool point along the straight line to a pose (a descent or a lift)
// Torque goes on first when it is off. A move that ends in ABORTED or PREEMPTED is a result
// (succeeded false), not an exception; planning errors and refusals throw.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/host/clients/controller_client.hpp"
#include "armlab/host/motion/ik.hpp"
#include "armlab/host/motion/planner.hpp"
#include "armlab/host/ops/hooks.hpp"

namespace armlab::host::ops {

// Arrive properly: about 1 mm at full reach, well above one encoder count (1.5 mrad).
constexpr double kGoalTolerance = 0.003;  // [rad]

struct MoveResult {
  std::string what;  // "home", "waypoint 2", "line", ...
  bool succeeded = false;
  std::string state;              // SUCCEEDED, ABORTED, PREEMPTED
  std::string reason;             // the controller's, when it did not succeed
  double duration = 0;            // [s] planned; 0: already there
  double lower_bound = 0;         // [s] the slowest joint alone at its limits; 0: not known
  double max_tracking_error = 0;  // [rad]
  std::size_t points = 0;         // trajectory points sent (0: already there, nothing sent)
  std::vector<double> from;       // [rad] the setpoint the move started from
  std::vector<double> goal;       // [rad]
  std::vector<double> reached;    // [rad] measured once it ended
  std::string note;               // the IK's, for a pose (e.g. the pitch was adjusted)
};

// A tool pose in the world frame: SI units.
struct PoseTarget {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // [m] the tool point, world frame
  double pitch = 0;        // [rad] below horizontal (pi/2: straight down)
  double roll = 0;         // [rad] pointing down: the fingers' closing yaw, world frame
  double pitch_range = 0;  // [rad] accept the nearest reachable pitch within this; 0: exact
};

// The joint move from `from` to `goal` at the limits, stretched in time (the same path,
// velocities and accelerations scaled down) to `seconds` when that is longer.
[[nodiscard]] TimedMove plan_joint_move(const ArmConfig& config, const std::vector<double>& from,
                                        const std::vector<double>& goal, double seconds = 0);
// The IK's solutions for `target`, the nearest to `current` first (target.fold_cube_symmetry
// on: a cube's quarter turns are one grasp).
[[nodiscard]] IkResult solve_pose(const ArmConfig& config, const PoseTarget& target,
                                  const std::vector<double>& current);

MoveResult move_joints(ControllerClient& c, const ArmConfig& config,
                       const std::vector<double>& goal, const std::string& what, double seconds = 0,
                       const Hooks& hooks = {});
MoveResult move_pose(ControllerClient& c, const ArmConfig& config, const PoseTarget& target,
                     const std::string& what, const Hooks& hooks = {});
// Keeps the roll the arm has (the cube fold picked it when it got there); the arm must hold
// the target's pitch already.
MoveResult move_line(ControllerClient& c, const ArmConfig& config, const PoseTarget& target,
                     const Hooks& hooks = {});

// {move, ok, state, reason, duration_s, lower_bound_s, max_tracking_error_rad, joints_rad,
//  from_rad, goal_rad, points}
[[nodiscard]] nlohmann::json to_json(const MoveResult& r);
// "home: SUCCEEDED in 1.23 s (the limits allow 1.1 s for the slowest joint alone)", or
// "home: already there".
[[nodiscard]] std::string to_text(const MoveResult& r);

}  // namespace armlab::host::ops
