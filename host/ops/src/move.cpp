#include "armlab/host/ops/move.hpp"

#include <spdlog/spdlog.h>

#include <sstream>

#include "armlab/common/kinematics.hpp"
#include "armlab/host/motion/pick_place.hpp"

namespace armlab::host::ops {

namespace {

// Sends `m` and waits for its end (its duration and five seconds more).
MoveResult execute(ControllerClient& c, const ArmConfig& config, TimedMove m, MoveResult r,
                   const Hooks& hooks) {
  r.duration = m.trajectory.points.empty() ? 0 : m.duration;
  r.points = m.trajectory.points.size();
  if (r.points == 0) {
    r.succeeded = true;
    r.state = "SUCCEEDED";
    r.reached = r.from;
    return r;
  }
  hooks.check(r.what);
  m.trajectory.goal_tolerance = kGoalTolerance;
  spdlog::debug("{}: {} trajectory points over {:.3f} s", r.what, r.points, m.duration);
  const TrajectoryResult t = c.execute(
      m.trajectory, std::chrono::milliseconds(static_cast<long>(m.duration * 1000) + 5000));
  r.succeeded = t.succeeded;
  r.state = t.state;
  r.reason = t.reason;
  r.max_tracking_error = t.max_tracking_error;
  r.reached = present_joints(c, config.arm_joint_count());
  return r;
}

IkTarget world_target(const kin::ArmKinematics& k, const PoseTarget& t) {
  IkTarget ik = world_to_base_target(k, t.position, t.pitch, t.roll);
  ik.fold_cube_symmetry = true;
  return ik;
}

}  // namespace

TimedMove plan_joint_move(const ArmConfig& config, const std::vector<double>& from,
                          const std::vector<double>& goal, double seconds) {
  TimedMove m = JointPlanner(config).plan({from, goal});
  if (m.trajectory.points.empty() || seconds <= m.duration) return m;
  const double k = seconds / m.duration;
  for (TrajectoryPoint& p : m.trajectory.points) {
    p.time_from_start *= k;
    for (double& v : p.velocities) v /= k;
    for (double& a : p.accelerations) a /= k * k;
  }
  m.duration = seconds;
  return m;
}

IkResult solve_pose(const ArmConfig& config, const PoseTarget& target,
                    const std::vector<double>& current) {
  const kin::ArmKinematics k(config);
  const InverseKinematics ik(config);
  const IkTarget t = world_target(k, target);
  const kin::JointAngles q = kin::to_joint_angles(current);
  return target.pitch_range > 0 ? ik.solve_nearest_pitch(t, q, target.pitch_range) : ik.solve(t, q);
}

MoveResult move_joints(ControllerClient& c, const ArmConfig& config,
                       const std::vector<double>& goal, const std::string& what, double seconds,
                       const Hooks& hooks) {
  hooks.check(what);
  torque_on_if_off(c);
  MoveResult r;
  r.what = what;
  r.from = present_joints(c, config.arm_joint_count(), true);
  r.goal = goal;
  TimedMove m = plan_joint_move(config, r.from, goal, seconds);
  r.lower_bound = m.lower_bound;
  return execute(c, config, std::move(m), std::move(r), hooks);
}

MoveResult move_pose(ControllerClient& c, const ArmConfig& config, const PoseTarget& target,
                     const std::string& what, const Hooks& hooks) {
  hooks.check(what);
  torque_on_if_off(c);
  const std::vector<double> current = present_joints(c, config.arm_joint_count(), true);
  const IkResult ik = solve_pose(config, target, current);
  const auto& q = ik.solutions.front().q;
  MoveResult r = move_joints(c, config, std::vector<double>(q.begin(), q.end()), what, 0, hooks);
  r.note = ik.note;
  return r;
}

MoveResult move_line(ControllerClient& c, const ArmConfig& config, const PoseTarget& target,
                     const Hooks& hooks) {
  hooks.check("line");
  torque_on_if_off(c);
  MoveResult r;
  r.what = "line";
  r.from = present_joints(c, config.arm_joint_count(), true);
  const kin::ArmKinematics k(config);
  const kin::JointAngles current = kin::to_joint_angles(r.from);
  IkTarget t = world_target(k, target);
  const IkResult here = InverseKinematics(config).solve(
      {k.fk(current).translation(), t.pitch, t.roll, true}, current);
  t.roll = here.solutions.front().roll;
  t.fold_cube_symmetry = false;
  TimedMove m = CartesianPlanner(config).line(r.from, t);
  if (!m.trajectory.points.empty()) r.goal = m.trajectory.points.back().positions;
  return execute(c, config, std::move(m), std::move(r), hooks);
}

nlohmann::json to_json(const MoveResult& r) {
  return nlohmann::json{{"move", r.what},
                        {"ok", r.succeeded},
                        {"state", r.state},
                        {"reason", r.reason},
                        {"duration_s", r.duration},
                        {"lower_bound_s", r.lower_bound},
                        {"max_tracking_error_rad", r.max_tracking_error},
                        {"joints_rad", r.reached},
                        {"from_rad", r.from},
                        {"goal_rad", r.goal},
                        {"points", r.points}};
}

std::string to_text(const MoveResult& r) {
  std::ostringstream s;
  s << r.what << ": ";
  if (r.points == 0) {
    s << "already there";
    return s.str();
  }
  s << r.state << (r.reason.empty() ? "" : " (" + r.reason + ")") << " in ";
  s.precision(3);
  s << r.duration << " s";
  if (r.lower_bound > 0)
    s << " (the limits allow " << r.lower_bound << " s for the slowest joint alone)";
  return s.str();
}

}  // namespace armlab::host::ops
