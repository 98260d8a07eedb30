#include "armlab/host/motion/pick_place.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <sstream>

#include "armlab/common/arm_solids.hpp"
#include "armlab/common/error.hpp"
#include "armlab/host/clients/host_clock.hpp"
#include "controller.pb.h"

namespace armlab::host {

namespace {

constexpr double kReleaseRoom = 0.004;  // [m] between a released block and each pad

namespace pb = armlab::controller::v1;

std::string mm(const Eigen::Vector3d& p) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  s << "(" << p.x() * 1e3 << ", " << p.y() * 1e3 << ", " << p.z() * 1e3 << ") mm";
  return s.str();
}

double wrap(double a) {
  return std::remainder(a, 2 * kPi);
}

std::vector<double> to_vector(const kin::JointAngles& q) {
  return {q.begin(), q.end()};
}

}  // namespace

IkTarget world_to_base_target(const kin::ArmKinematics& kinematics,
                              const Eigen::Vector3d& world_point, double pitch, double world_yaw) {
  const Eigen::Isometry3d& wb = kinematics.world_from_base();
  IkTarget t;
  t.position = wb.inverse() * world_point;
  t.pitch = pitch;
  t.roll = world_yaw - std::atan2(wb.linear()(1, 0), wb.linear()(0, 0));
  return t;
}

PickPlacePlanner::PickPlacePlanner(const ArmConfig& config, PickPlaceOptions options)
    : config_(config),
      options_(options),
      fk_(config),
      ik_(config),
      joints_(config),
      lines_(config) {
  const auto check = [](bool ok, const std::string& what) {
    if (!ok) throw Error("pick and place options: " + what);
  };
  check(options.approach_height >= 0.01, "approach_height must be at least 0.01 m");
  check(options.safe_height > 0, "safe_height must be above the board");
  check(options.grasp_depth > 0 && options.grasp_depth < 1, "grasp_depth must be within (0, 1)");
  check(options.release_clearance >= 0 && options.release_clearance < 0.05,
        "release_clearance must be within 0..0.05 m");
  check(options.max_pitch_change >= 0 && options.max_pitch_change <= kPi / 2,
        "max_pitch_change must be within 0..pi/2 rad");
  check(options.transit_clearance >= 0, "transit_clearance must be >= 0");
}

IkTarget PickPlacePlanner::base_target(const Eigen::Vector3d& world_point, double pitch,
                                       double world_yaw, bool fold) const {
  IkTarget t = world_to_base_target(fk_, world_point, pitch, world_yaw);
  t.fold_cube_symmetry = fold;
  return t;
}

void PickPlacePlanner::append_line(kin::JointAngles& q, const IkTarget& target, const char* label,
                                   PickPlacePlan& plan) const {
  PlanStep s;
  s.kind = PlanStep::Kind::kMove;
  s.label = label;
  try {
    s.move = lines_.line(to_vector(q), target);
  } catch (const Error& e) {
    throw Error(std::string(label) + " to " + mm(fk_.world_from_base() * target.position) + ": " +
                e.what());
  }
  if (!s.move.trajectory.points.empty())
    q = kin::to_joint_angles(s.move.trajectory.points.back().positions);
  s.end = q;
  plan.motion_time += s.move.duration;
  plan.steps.push_back(std::move(s));
}

bool PickPlacePlanner::sweeps_through(const kin::JointAngles& a, const kin::JointAngles& b,
                                      const KeepOut& column, double held) const {
  Eigen::Isometry3d box = Eigen::Isometry3d::Identity();
  box.translation() = Eigen::Vector3d(column.xy.x(), column.xy.y(), column.top / 2);
  const Eigen::Vector3d half(column.half, column.half, column.top / 2);
  for (int k = 0; k <= 40; ++k) {
    kin::JointAngles m{};
    for (std::size_t j = 0; j < m.size(); ++j) m[j] = a[j] + (b[j] - a[j]) * k / 40.0;
    for (const kin::Solid& solid : kin::arm_solids(fk_, m, std::max(held / 2, 0.012))) {
      if (kin::boxes_overlap(solid.pose, solid.half_extents, box, half)) return true;
    }
    if (held > 0 &&
        kin::boxes_overlap(fk_.fk_world(m), Eigen::Vector3d::Constant(held / 2), box, half))
      return true;
  }
  return false;
}

std::vector<kin::JointAngles> PickPlacePlanner::clear_legs(const kin::JointAngles& from,
                                                           const kin::JointAngles& to,
                                                           const Sweep& sweep) const {
  if (sweep.keep_out == nullptr || !sweeps_through(from, to, *sweep.keep_out, sweep.held))
    return {to};
  // Take that shape where the arm points now, then turn the waist alone: turning, nothing
  // comes nearer the stack than the held block's far side.
  kin::JointAngles shaped = to;
  shaped[0] = from[0];
  if (sweeps_through(from, shaped, *sweep.keep_out, sweep.held) ||
      sweeps_through(shaped, to, *sweep.keep_out, sweep.held))
    throw Error("the joint move to " + mm(fk_.fk_world(to).translation()) +
                " sweeps the arm through the stack, turned there or not");
  return {shaped, to};
}

void PickPlacePlanner::append_move(kin::JointAngles& q, const kin::JointAngles& goal,
                                   const char* label, PickPlacePlan& plan) const {
  // The tool's lowest point along the straight joint-space path, by FK.
  const auto lowest = [&](const kin::JointAngles& a, const kin::JointAngles& b) {
    double z = 1e9;
    for (int k = 0; k <= 40; ++k) {
      kin::JointAngles m{};
      for (std::size_t j = 0; j < m.size(); ++j) m[j] = a[j] + (b[j] - a[j]) * k / 40.0;
      z = std::min(z, fk_.fk_world(m).translation().z());
    }
    return z;
  };
  const auto clear = [&](const kin::JointAngles& a, const kin::JointAngles& b) {
    const double ends =
        std::min(fk_.fk_world(a).translation().z(), fk_.fk_world(b).translation().z());
    return lowest(a, b) >= std::min(ends, options_.safe_height) - options_.transit_clearance;
  };
  std::vector<kin::JointAngles> legs{goal};
  if (!clear(q, goal)) {
    // Through a point above the middle of the two tool points, pointing down.
    const Eigen::Vector3d a = fk_.fk_world(q).translation(), b = fk_.fk_world(goal).translation();
    Eigen::Vector3d mid = 0.5 * (a + b);
    mid.z() = std::max({a.z(), b.z(), options_.safe_height}) + 0.05;
    const IkTarget t = base_target(mid, kPi / 2, 0, true);
    const IkResult r = ik_.solve_nearest_pitch(t, q, options_.max_pitch_change);
    const kin::JointAngles via = r.solutions.front().q;
    if (!clear(q, via) || !clear(via, goal)) {
      throw Error(std::string(label) + ": the joint move from " + mm(a) + " to " + mm(b) +
                  " dips more than " + std::to_string(options_.transit_clearance) +
                  " m below its ends, also through " + mm(mid));
    }
    legs = {via, goal};
  }
  for (const kin::JointAngles& g : legs) {
    PlanStep s;
    s.kind = PlanStep::Kind::kMove;
    s.label = label;
    s.move = joints_.plan({to_vector(q), to_vector(g)});
    q = g;
    s.end = q;
    plan.motion_time += s.move.duration;
    plan.steps.push_back(std::move(s));
  }
}

void PickPlacePlanner::lift_to_safe_height(kin::JointAngles& q, PickPlacePlan& plan) const {
  const Eigen::Isometry3d tool = fk_.fk_world(q);
  if (tool.translation().z() >= options_.safe_height - 0.005) return;
  // The present grasp pitch and roll (see ik.hpp): up along a vertical line keeping them.
  const Eigen::Isometry3d base_tool = fk_.fk(q);
  const Eigen::Vector3d p = base_tool.translation();
  const Eigen::Vector3d x = base_tool.linear().col(0);
  const double alpha = std::atan2(p.y(), p.x());
  const Eigen::Vector3d u(std::cos(alpha), std::sin(alpha), 0);
  IkTarget t;
  t.pitch = std::atan2(-x.z(), x.dot(u));
  t.roll = wrap(q[0] + kPi / 2 - q[4]);
  t.position =
      fk_.world_from_base().inverse() *
      Eigen::Vector3d(tool.translation().x(), tool.translation().y(), options_.safe_height);
  try {
    append_line(q, t, "lift", plan);
  } catch (const Error&) {
    // No straight line up from here (a folded pose): a joint move to the point above.
    t.fold_cube_symmetry = true;
    const IkResult r = ik_.solve_nearest_pitch(t, q, options_.max_pitch_change);
    append_move(q, r.solutions.front().q, "lift", plan);
  }
}

void PickPlacePlanner::vertical_visit(kin::JointAngles& q, const Eigen::Vector3d& grasp_world,
                                      const IkTarget& shape, PlanStep::Kind action,
                                      const char* down, const char* up, const Sweep& sweep,
                                      PickPlacePlan& plan) const {
  Approach way;
  way.grasp = grasp_world;
  // Level, toward the arm's axis from the grasp point.
  way.inward = fk_.world_from_base().translation() - grasp_world;
  way.inward.z() = 0;
  way.inward.normalize();
  // The point above must be reachable at the same pitch as the grasp point, for the line
  // between them. Far out it may not be: then tilt further toward horizontal (within
  // max_pitch_change of straight down), and failing that, approach from approach_height
  // only, under the safe height.
  way.base_from_world = fk_.world_from_base().inverse();
  const double full_rise =
      std::max(options_.approach_height, options_.safe_height - grasp_world.z());
  std::optional<std::string> first_error;
  for (const double rise : {full_rise, options_.approach_height}) {
    for (double pitch = shape.pitch; kPi / 2 - pitch <= options_.max_pitch_change + 1e-9;
         pitch -= 0.02) {
      way.rise = rise;
      way.above = way.at = shape;
      way.above.pitch = way.at.pitch = pitch;
      way.above.position = way.base_from_world * (grasp_world + Eigen::Vector3d(0, 0, rise));
      way.at.position = way.base_from_world * grasp_world;
      IkResult ra;
      try {
        (void)ik_.solve(way.at, q);
        ra = ik_.solve(way.above, q);
      } catch (const Error& e) {
        if (!first_error) {
          first_error =
              "approach " + mm(grasp_world + Eigen::Vector3d(0, 0, rise)) + ": " + e.what();
        }
        continue;
      }
      // The lines down and up may still cross a singularity from this solution above (the
      // arm near straight, elbow up and down close): then the next solution, the next pitch.
      for (const IkSolution& start : ra.solutions) {
        PickPlacePlan tried = plan;
        kin::JointAngles qt = q;
        if (std::abs(pitch - shape.pitch) > 1e-9 || rise < full_rise) {
          std::ostringstream note;
          note.precision(3);
          note << "approach from " << rise * 1e3 << " mm above at pitch " << pitch
               << " rad (the point above is out of reach at pitch " << shape.pitch << " rad)";
          tried.note += (tried.note.empty() ? "" : "; ") + note.str();
        }
        try {
          tried.pitch = pitch;
          visit_from(qt, way, start, action, down, up, sweep, tried);
        } catch (const Error& e) {
          if (!first_error) first_error = std::string(down) + ": " + e.what();
          continue;
        }
        plan = std::move(tried);
        q = qt;
        return;
      }
    }
  }
  throw Error(*first_error);
}

void PickPlacePlanner::visit_from(kin::JointAngles& q, const Approach& way, const IkSolution& start,
                                  PlanStep::Kind action, const char* down, const char* up,
                                  const Sweep& sweep, PickPlacePlan& plan) const {
  const Eigen::Vector3d above_world = way.grasp + Eigen::Vector3d(0, 0, way.rise);
  if (sweep.back_out > 0) {
    // The way the retreat goes, reversed: to back_out inward of the point above, then
    // level out over it.
    IkTarget in = way.above;
    in.position = way.base_from_world * (above_world + way.inward * sweep.back_out);
    // On the branch of this solution above: the level line out keeps it.
    const IkResult ri = ik_.solve(in, q);
    const auto same =
        std::find_if(ri.solutions.begin(), ri.solutions.end(), [&](const IkSolution& c) {
          return c.elbow_up == start.elbow_up && c.waist_flipped == start.waist_flipped;
        });
    if (same == ri.solutions.end()) throw Error("no solution inward on its branch");
    const kin::JointAngles in_q = same->q;
    for (const kin::JointAngles& leg : clear_legs(q, in_q, sweep))
      append_move(q, leg, "approach", plan);
    append_line(q, way.above, "approach", plan);
  } else {
    for (const kin::JointAngles& leg : clear_legs(q, start.q, sweep))
      append_move(q, leg, "approach", plan);
  }
  append_line(q, way.at, down, plan);
  PlanStep g;
  g.kind = action;
  g.label = action == PlanStep::Kind::kClose ? "close" : "open";
  g.end = q;
  // A place's open: the block is free once the pads clear it by 4 mm a side.
  if (action == PlanStep::Kind::kOpen && sweep.held > 0)
    g.release_opening = sweep.held + 2 * kReleaseRoom;
  plan.steps.push_back(g);
  if (sweep.back_out > 0) {
    // Level, straight toward the arm's axis: the open pads slide past the block's sides
    // and the fingers come off it before anything turns.
    IkTarget out = way.at;
    out.position = way.base_from_world * (way.grasp + way.inward * sweep.back_out);
    append_line(q, out, up, plan);
  } else {
    append_line(q, way.above, up, plan);
  }
}

void PickPlacePlanner::visit(kin::JointAngles& q, const Eigen::Vector3d& point, double yaw,
                             bool either_pair, std::optional<double> pitch, const Sweep& sweep,
                             const std::string& what, PlanStep::Kind action, const char* up,
                             PickPlacePlan& plan) const {
  // Straight down if it can, else the nearest pitch that works (or the pitch given); the
  // roll folded by the cube's symmetry to the faces nearest the wrist.
  IkResult r;
  try {
    if (pitch) {
      r = ik_.solve(base_target(point, *pitch, yaw, either_pair), q);
      r.pitch_used = *pitch;
    } else {
      r = ik_.solve_nearest_pitch(base_target(point, kPi / 2, yaw, either_pair), q,
                                  options_.max_pitch_change);
    }
  } catch (const Error& e) {
    throw Error(what + ": " + e.what());
  }
  plan.pitch = r.pitch_used;
  plan.note = r.note;
  IkTarget shape;
  shape.pitch = r.pitch_used;
  shape.roll = r.solutions.front().roll;
  vertical_visit(q, point, shape, action, "descend", up, sweep, plan);
}

PickPlacePlan PickPlacePlanner::pick(const kin::JointAngles& current,
                                     const PickTarget& block) const {
  if (!(block.size > 0.005 && block.size < 0.1))
    throw Error("pick: block size " + std::to_string(block.size) + " m is outside 0.005..0.1 m");
  PickPlacePlan plan;
  kin::JointAngles q = current;
  lift_to_safe_height(q, plan);
  PlanStep open;
  open.kind = PlanStep::Kind::kOpen;
  open.label = "open";
  open.end = q;
  plan.steps.push_back(open);
  const Eigen::Vector3d grasp =
      block.top_centre - Eigen::Vector3d(0, 0, options_.grasp_depth * block.size);
  visit(q, grasp, block.yaw, block.either_pair, std::nullopt, Sweep{},
        "pick at " + mm(block.top_centre), PlanStep::Kind::kClose, "lift", plan);
  return plan;
}

PickPlacePlan PickPlacePlanner::place(const kin::JointAngles& current, const PlaceTarget& where,
                                      double size) const {
  if (!(size > 0.005 && size < 0.1))
    throw Error("place: block size " + std::to_string(size) + " m is outside 0.005..0.1 m");
  PickPlacePlan plan;
  kin::JointAngles q = current;
  lift_to_safe_height(q, plan);
  const Eigen::Vector3d release =
      where.surface +
      Eigen::Vector3d(0, 0, (1 - options_.grasp_depth) * size + options_.release_clearance);
  double yaw = where.yaw;
  bool either = where.either_pair;
  if (where.level_pads) {
    // The closing direction across the arm's reach, horizontal at any pitch (wrist_rotate 0,
    // or pi reaching back over the base): q_wrist_rotate = q_waist + pi/2 - roll.
    const Eigen::Vector3d out = release - fk_.world_from_base().translation();
    yaw = std::atan2(out.y(), out.x()) + kPi / 2;
    either = false;
  }
  Sweep sweep;
  sweep.back_out = where.back_out;
  sweep.keep_out = where.keep_out ? &*where.keep_out : nullptr;
  sweep.held = size;
  visit(q, release, yaw, either, where.pitch, sweep, "place at " + mm(where.surface),
        PlanStep::Kind::kOpen, "retreat", plan);
  return plan;
}

PickPlacePlan PickPlacePlanner::pick_and_place(const kin::JointAngles& current,
                                               const PickTarget& block,
                                               const PlaceTarget& where) const {
  PickPlacePlan plan = pick(current, block);
  PickPlacePlan second = place(plan.end(), where, block.size);
  for (PlanStep& s : second.steps) plan.steps.push_back(std::move(s));
  plan.motion_time += second.motion_time;
  if (!second.note.empty()) plan.note += (plan.note.empty() ? "" : "; ") + second.note;
  return plan;
}

PickPlacePlan PickPlacePlanner::go_to(const kin::JointAngles& current, const kin::JointAngles& goal,
                                      const char* label) const {
  PickPlacePlan plan;
  kin::JointAngles q = current;
  lift_to_safe_height(q, plan);
  append_move(q, goal, label, plan);
  return plan;
}

namespace {

// The gripper joint's angle in a state (0 when the arm has no gripper joint).
double gripper_angle(const pb::JointState& s, int gripper) {
  return gripper >= 0 && gripper < s.joints_size() ? s.joints(gripper).position() : 0.0;
}

// A move step: its trajectory awaited to its result (the goal within 3 mrad); throws
// MoveAborted when it does not succeed.
void run_move(ControllerClient& client, const PlanStep& step, int gripper, StepReport& report) {
  JointTrajectory t = step.move.trajectory;
  t.goal_tolerance = 0.003;
  const auto r = client.execute(
      t, std::chrono::milliseconds(static_cast<long>(step.move.duration * 1000) + 5000));
  if (!r.succeeded) {
    throw MoveAborted(step.label + ": " + r.state +
                      (r.reason.empty() ? "" : " (" + r.reason + ")"));
  }
  report.state = r.state;
  report.gripper = gripper_angle(client.next_state(std::chrono::milliseconds(1000)), gripper);
}

// A gripper step, once commanded: waits until the fingers stop ("done"), a release's pads
// clear the block ("released"), or `timeout` [s] passes ("timeout").
void await_gripper(ControllerClient& client, const ArmConfig& config, const PlanStep& step,
                   int gripper, double timeout, StepReport& report) {
  // The fingers have stopped (on a block, or at their end) once the gripper joint has
  // been still for 150 ms, after at least 200 ms of travel time.
  // [s] on the host's clock (simulated in lockstep).
  const double start = clock::now();
  double still_since = start;
  double last = 0;
  bool first = true;
  report.state = "timeout";
  while (clock::now() - start < timeout) {
    const pb::JointState s = client.next_state(std::chrono::milliseconds(500));
    const double a = gripper_angle(s, gripper);
    const double now = clock::now();
    if (first || std::abs(a - last) > 0.002) still_since = now;
    first = false;
    last = a;
    if (now - start > 0.200 && now - still_since > 0.150) {
      report.state = "done";
      break;
    }
    // Releasing: done once the pads clear the block (they open on through the retreat).
    if (step.release_opening > 0 &&
        2 * (config.finger_offset(a) - config.gripper.pad_thickness) >= step.release_opening) {
      report.state = "released";
      break;
    }
  }
  report.gripper = last;
}

}  // namespace

void execute_plan(ControllerClient& client, const ArmConfig& config, const PickPlacePlan& plan,
                  const std::function<void(const StepReport&)>& progress,
                  std::chrono::milliseconds gripper_timeout) {
  const int gripper = config.joint_index(config.gripper.joint);
  for (const PlanStep& step : plan.steps) {
    StepReport report;
    report.step = &step;
    if (step.kind == PlanStep::Kind::kMove) {
      if (step.move.trajectory.points.empty()) continue;
      run_move(client, step, gripper, report);
    } else {
      // Already open (an open before a pick, after a place opened it): nothing to wait for.
      if (step.kind == PlanStep::Kind::kOpen && gripper >= 0) {
        const double now_at = gripper_angle(client.state(), gripper);
        if (now_at >= config.joints[static_cast<std::size_t>(gripper)].upper - 0.05) {
          report.state = "done";
          report.gripper = now_at;
          if (progress) progress(report);
          continue;
        }
      }
      if (step.kind == PlanStep::Kind::kClose)
        client.gripper_close();
      else
        client.gripper_open();
      await_gripper(client, config, step, gripper,
                    std::chrono::duration<double>(gripper_timeout).count(), report);
    }
    if (progress) progress(report);
  }
}

}  // namespace armlab::host
