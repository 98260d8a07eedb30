// The arm's motion subcommands: fk, state, torque, gripper, home, sleep, move, ik.
#include <spdlog/spdlog.h>

#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "arm_session.hpp"
#include "armlab/common/endpoint.hpp"
#include "armlab/common/error.hpp"
#include "armlab/host/motion/ik.hpp"
#include "armlab/host/motion/planner.hpp"
#include "armlab/host/ops/move.hpp"
#include "controller.pb.h"
#include "health_output.hpp"
#include "registry.hpp"

namespace armlab::host::cli {

namespace {

namespace pb = armlab::controller::v1;
using json = nlohmann::json;

json pose_json(const Eigen::Isometry3d& world, const Eigen::Isometry3d& base) {
  const auto zyz = kin::to_zyz(world.linear());
  const auto rpy = kin::to_rpy(world.linear());
  json j;
  j["position_mm"] = {world.translation().x() * 1e3, world.translation().y() * 1e3,
                      world.translation().z() * 1e3};
  j["base_position_mm"] = {base.translation().x() * 1e3, base.translation().y() * 1e3,
                           base.translation().z() * 1e3};
  j["rotation"] = json::array();
  for (int r = 0; r < 3; ++r)
    j["rotation"].push_back({world.linear()(r, 0), world.linear()(r, 1), world.linear()(r, 2)});
  j["zyz_deg"] = {{"phi", deg(zyz.phi)}, {"theta", deg(zyz.theta)}, {"psi", deg(zyz.psi)}};
  j["rpy_deg"] = {{"roll", deg(rpy.roll)}, {"pitch", deg(rpy.pitch)}, {"yaw", deg(rpy.yaw)}};
  return j;
}

void print_pose(const json& p) {
  std::cout << std::fixed << std::setprecision(2) << "tool (world) x "
            << p["position_mm"][0].get<double>() << " y " << p["position_mm"][1].get<double>()
            << " z " << p["position_mm"][2].get<double>() << " mm\n"
            << "  ZYZ phi " << p["zyz_deg"]["phi"].get<double>() << " theta "
            << p["zyz_deg"]["theta"].get<double>() << " psi " << p["zyz_deg"]["psi"].get<double>()
            << " deg\n"
            << "  roll " << p["rpy_deg"]["roll"].get<double>() << " pitch "
            << p["rpy_deg"]["pitch"].get<double>() << " yaw " << p["rpy_deg"]["yaw"].get<double>()
            << " deg\n";
}

// A tool pose given in the world frame in millimetres and degrees (the command line's
// units), in metres and radians.
ops::PoseTarget pose_target(const std::vector<double>& pose, double pitch_range_deg) {
  ops::PoseTarget t;
  t.position = Eigen::Vector3d(pose[0], pose[1], pose[2]) * 1e-3;
  t.pitch = pose[3] * kPi / 180.0;
  t.roll = pose[4] * kPi / 180.0;
  t.pitch_range = pitch_range_deg * kPi / 180.0;
  return t;
}

void add_fk(Registry& r) {
  auto q = std::make_shared<std::vector<double>>();
  const GlobalOptions& g = r.globals();
  auto* fk = r.add("fk", "Forward kinematics: tool pose for five joint angles (radians)", [q, &g] {
    const ArmConfig config = load_config(g);
    const kin::ArmKinematics k(config);
    const auto a = kin::to_joint_angles(*q);
    const json p = pose_json(k.fk_world(a), k.fk(a));
    if (g.json) {
      json out = p;
      out["model"] = k.model();
      out["tool_point"] = config.kinematics.tool_point;
      std::cout << out.dump() << "\n";
    } else {
      print_pose(p);
    }
    return 0;
  });
  fk->add_option("joints", *q, "waist shoulder elbow wrist_angle wrist_rotate [rad]")
      ->required()
      ->expected(5);
  r.finite(fk).joints(*q);
}

// The control loop's statistics as the controller keeps them (since it started).
json loop_json(const pb::LoopStatistics& l) {
  return {{"rate_hz", l.rate()},
          {"cycles", l.cycles()},
          {"overruns", l.overruns()},
          {"period_mean_s", l.period_mean()},
          {"jitter_p99_s", l.jitter_p99()},
          {"jitter_max_s", l.jitter_max()},
          {"cycle_time_max_s", l.cycle_time_max()},
          {"read_timeouts", l.read_timeouts()},
          {"crc_errors", l.crc_errors()},
          {"fast_sync_read", l.using_fast_sync_read()}};
}

// state: the lifecycle (with the fault's reason), the loop, the joints, each servo's health,
// the tool.
int run_state(const GlobalOptions& g) {
  ArmSession s(g, "armlab-host state", false);
  const pb::JointState js = s.client.state();
  const pb::ControllerStatus st = s.client.status();
  const kin::ArmKinematics k(s.config);
  std::vector<double> q;
  for (int i = 0; i < js.joints_size(); ++i) q.push_back(js.joints(i).position());
  const json tool = pose_json(k.fk_world(kin::to_joint_angles(q)), k.fk(kin::to_joint_angles(q)));
  if (g.json) {
    json j;
    j["lifecycle"] = pb::ControllerStatus::Lifecycle_Name(st.lifecycle());
    j["fault_reason"] = st.fault_reason();
    j["estop_latched"] = st.estop_latched();
    j["estop_reason"] = st.estop_reason();
    j["age_s"] = js.age();
    j["loop"] = loop_json(st.loop());
    for (const auto& joint : js.joints())
      j["joints"][joint.name()] = {{"position", joint.position()},
                                   {"velocity", joint.velocity()},
                                   {"effort", joint.effort()}};
    j["servos"] = servos_json(s.config, js);
    j["tool"] = tool;
    std::cout << j.dump() << "\n";
    return 0;
  }
  std::cout << "controller " << lifecycle_text(st) << ", data age " << js.age() * 1e3 << " ms\n";
  const pb::LoopStatistics& l = st.loop();
  std::cout << "loop " << l.rate() << " Hz: " << l.cycles() << " cycles, " << l.overruns()
            << " overruns, jitter p99 " << l.jitter_p99() * 1e6 << " us, " << l.read_timeouts()
            << " read timeouts, " << l.crc_errors() << " CRC errors\n";
  for (const auto& joint : js.joints()) {
    std::cout << "  " << std::setw(13) << std::left << joint.name() << std::right << std::fixed
              << std::setprecision(4) << std::setw(9) << joint.position() << " rad " << std::setw(8)
              << joint.velocity() << " rad/s\n";
  }
  std::cout << "servos:\n";
  print_servos(s.config, js);
  print_pose(tool);
  return 0;
}

void add_state_torque_gripper(Registry& r) {
  const GlobalOptions& g = r.globals();
  r.add("state", "Print the arm's joint state and the controller's status (as an observer)",
        [&g] { return run_state(g); });
  auto torque_arg = std::make_shared<std::string>();
  auto* torque =
      r.add("torque", "Torque on (hold) or off (move the arm by hand)", [torque_arg, &g] {
        ArmSession s(g);
        s.client.set_torque(*torque_arg == "on");
        std::cout << (g.json ? json{{"torque", *torque_arg}}.dump() : "torque " + *torque_arg)
                  << "\n";
        return 0;
      });
  torque->add_option("on|off", *torque_arg)->required()->check(CLI::IsMember({"on", "off"}));
  struct Gripper {
    std::string arg;
    double effort = 0;
  };
  auto gr = std::make_shared<Gripper>();
  auto* gripper = r.add("gripper", "Open or close the gripper", [gr, &g] {
    ArmSession s(g);
    torque_on_if_off(s.client);
    if (gr->arg == "open")
      s.client.gripper_open(gr->effort);
    else
      s.client.gripper_close(gr->effort);
    std::cout << (g.json ? json{{"gripper", gr->arg}}.dump() : "gripper " + gr->arg) << "\n";
    return 0;
  });
  gripper->add_option("open|close", gr->arg)->required()->check(CLI::IsMember({"open", "close"}));
  gripper->add_option("--effort", gr->effort, "Share of full PWM, 0..1 (0 = configured default)")
      ->check(CLI::Range(0.0, 1.0));
  r.finite(gripper).value("--effort", gr->effort);
}

struct MoveArgs {
  std::vector<double> joints;  // [rad]
  std::vector<double> pose;    // X Y Z [mm] PITCH ROLL [deg]
  bool line = false;
  double pitch_range = 0;  // [deg]
};

int run_move(const GlobalOptions& g, const MoveArgs& a) {
  ArmSession s(g);
  if (a.pose.empty() && a.joints.empty()) throw Error("move: give --joints or --pose");
  if (a.pose.empty())
    return print_move(ops::move_joints(s.client, s.config, a.joints, "move"), g.json);
  const ops::PoseTarget t = pose_target(a.pose, a.pitch_range);
  const ops::MoveResult r = a.line ? ops::move_line(s.client, s.config, t)
                                   : ops::move_pose(s.client, s.config, t, "move");
  if (!r.note.empty() && !g.json) std::cout << r.note << "\n";
  return print_move(r, g.json);
}

void add_home_sleep_move(Registry& r) {
  const GlobalOptions& g = r.globals();
  r.add("home", "Move to the home pose (all joints 0)", [&g] {
    ArmSession s(g);
    return print_move(ops::move_joints(s.client, s.config, s.config.home, "home"), g.json);
  });
  r.add("sleep", "Move to the sleep pose", [&g] {
    ArmSession s(g);
    return print_move(ops::move_joints(s.client, s.config, s.config.sleep, "sleep"), g.json);
  });
  auto a = std::make_shared<MoveArgs>();
  auto* move =
      r.add("move", "Move to joint angles, or a tool pose, in the shortest time the limits allow",
            [a, &g] { return run_move(g, *a); });
  auto* joints =
      move->add_option("--joints", a->joints, "waist shoulder elbow wrist_angle wrist_rotate [rad]")
          ->expected(5);
  auto* pose =
      move->add_option(
              "--pose", a->pose,
              "X Y Z PITCH ROLL: tool point in the world frame [mm], grasp pitch below horizontal "
              "(90 = straight down) and roll (pointing down: the fingers' closing yaw) [deg]")
          ->expected(5);
  joints->excludes(pose);
  move->add_flag("--line", a->line,
                 "With --pose: move the tool point along the straight line from where it is (a "
                 "descent or a lift; "
                 "the arm must already hold the target's pitch and roll)");
  move->add_option("--pitch-range", a->pitch_range,
                   "With --pose: accept the nearest reachable pitch within this many degrees")
      ->check(CLI::Range(0.0, 180.0));
  r.finite(move)
      .joints(a->joints)
      .values({"--pose X", "--pose Y", "--pose Z", "--pose PITCH", "--pose ROLL"}, a->pose)
      .value("--pitch-range", a->pitch_range);
}

int run_ik(const GlobalOptions& g, const std::vector<double>& pose, double pitch_range) {
  const ArmConfig config = load_config(g);
  const IkResult r = ops::solve_pose(config, pose_target(pose, pitch_range), config.home);
  if (g.json) {
    json j;
    j["pitch_used_deg"] = deg(r.pitch_used);
    j["pitch_adjusted"] = r.pitch_adjusted;
    j["note"] = r.note;
    for (const auto& sol : r.solutions) {
      j["solutions"].push_back({{"joints_rad", sol.q},
                                {"elbow_up", sol.elbow_up},
                                {"waist_flipped", sol.waist_flipped},
                                {"cost", sol.cost}});
    }
    std::cout << j.dump() << "\n";
    return 0;
  }
  if (!r.note.empty()) std::cout << r.note << "\n";
  for (const auto& sol : r.solutions) {
    std::cout << std::fixed << std::setprecision(4) << (sol.elbow_up ? "elbow up  " : "elbow down")
              << (sol.waist_flipped ? ", flipped: " : ":          ");
    for (const double v : sol.q) std::cout << " " << std::setw(8) << v;
    std::cout << " rad\n";
  }
  return 0;
}

void add_ik(Registry& r) {
  struct IkArgs {
    std::vector<double> pose;
    double pitch_range = 0;
  };
  auto a = std::make_shared<IkArgs>();
  const GlobalOptions& g = r.globals();
  auto* ik =
      r.add("ik", "Every joint solution for a tool pose (world frame, mm and degrees), best first",
            [a, &g] { return run_ik(g, a->pose, a->pitch_range); });
  ik->add_option("pose", a->pose, "X Y Z PITCH ROLL [mm, deg]")->required()->expected(5);
  ik->add_option("--pitch-range", a->pitch_range,
                 "Accept the nearest reachable pitch within this many degrees")
      ->check(CLI::Range(0.0, 180.0));
  r.finite(ik)
      .values({"X", "Y", "Z", "PITCH", "ROLL"}, a->pose)
      .value("--pitch-range", a->pitch_range);
}

}  // namespace

void register_motion_commands(Registry& r) {
  add_fk(r);
  add_state_torque_gripper(r);
  add_home_sleep_move(r);
  add_ik(r);
}

}  // namespace armlab::host::cli
