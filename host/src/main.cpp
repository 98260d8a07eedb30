// armlab-host: the lab-PC command line. Thin main: each subcommand parses its options and
// calls the host library (kinematics, planner, controller client).
#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/endpoint.hpp"
#include "armlab/common/error.hpp"
#include "armlab/common/kinematics.hpp"
#include "armlab/common/workspace.hpp"
#include "armlab/host/controller_client.hpp"
#include "armlab/host/hil_client.hpp"
#include "armlab/host/ik.hpp"
#include "armlab/host/pick_place.hpp"
#include "armlab/host/planner.hpp"
#include "armlab/host/plot.hpp"
#include "colour_command.hpp"
#include "controller.pb.h"
#include "hil.pb.h"
#include "intrinsics_command.hpp"
#include "vision_commands.hpp"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop.store(true);
}

using json = nlohmann::json;
namespace pb = armlab::controller::v1;

double deg(double rad) {
  return rad * 180.0 / armlab::kPi;
}

json pose_json(const Eigen::Isometry3d& world, const Eigen::Isometry3d& base) {
  const auto zyz = armlab::kin::to_zyz(world.linear());
  const auto rpy = armlab::kin::to_rpy(world.linear());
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

armlab::kin::JointAngles to_angles(const std::vector<double>& q) {
  armlab::kin::JointAngles a{};
  for (std::size_t i = 0; i < a.size() && i < q.size(); ++i) a[i] = q[i];
  return a;
}

// Present arm joint angles from the controller's stream: measured, or the commanded
// setpoint (what a new trajectory starts from) with `commanded`.
std::vector<double> present_joints(armlab::host::ControllerClient& c, std::size_t n,
                                   bool commanded = false) {
  const pb::JointState s = c.next_state(std::chrono::milliseconds(1000));
  std::vector<double> q;
  for (int i = 0; i < s.joints_size() && q.size() < n; ++i) {
    q.push_back(commanded ? s.joints(i).commanded_position() : s.joints(i).position());
  }
  return q;
}

int move_to(armlab::host::ControllerClient& c, const armlab::ArmConfig& config,
            const std::vector<double>& goal, bool as_json, const std::string& what) {
  const pb::ControllerStatus st = c.status();
  if (st.lifecycle() == pb::ControllerStatus::TORQUE_OFF) c.set_torque(true);
  // Plan from the setpoint the controller holds, so the first segment has no offset to make up.
  const std::vector<double> from = present_joints(c, config.arm_joint_count(), true);
  const armlab::host::JointPlanner planner(config);
  armlab::host::TimedMove m = planner.plan({from, goal});
  // Arrive properly: about 1 mm at full reach, well above one encoder count (1.5 mrad).
  m.trajectory.goal_tolerance = 0.003;
  if (m.trajectory.points.empty()) {
    if (as_json)
      std::cout << json{{"move", what}, {"state", "SUCCEEDED"}, {"duration_s", 0.0}}.dump() << "\n";
    else
      std::cout << what << ": already there\n";
    return 0;
  }
  const auto r = c.execute(m.trajectory,
                           std::chrono::milliseconds(static_cast<long>(m.duration * 1000) + 5000));
  const std::vector<double> reached = present_joints(c, config.arm_joint_count());
  if (as_json) {
    std::cout << json{{"move", what},
                      {"state", r.state},
                      {"reason", r.reason},
                      {"duration_s", m.duration},
                      {"lower_bound_s", m.lower_bound},
                      {"max_tracking_error_rad", r.max_tracking_error},
                      {"joints_rad", reached}}
                     .dump()
              << "\n";
  } else {
    std::cout << what << ": " << r.state << (r.reason.empty() ? "" : " (" + r.reason + ")")
              << " in " << std::setprecision(3) << m.duration << " s (the limits allow "
              << m.lower_bound << " s for the slowest joint alone)\n";
  }
  return r.succeeded ? 0 : 3;
}

// A tool target given in the world frame in millimetres and degrees (the command line's
// units), as the IK's base-frame target in metres and radians.
armlab::host::IkTarget world_target(const armlab::kin::ArmKinematics& k,
                                    const std::vector<double>& pose) {
  armlab::host::IkTarget t = armlab::host::world_to_base_target(
      k, Eigen::Vector3d(pose[0], pose[1], pose[2]) * 1e-3, pose[3] * armlab::kPi / 180.0,
      pose[4] * armlab::kPi / 180.0);
  t.fold_cube_symmetry = true;
  return t;
}

armlab::host::IkResult solve_pose(const armlab::ArmConfig& config, const std::vector<double>& pose,
                                  const std::vector<double>& current, double pitch_range_deg) {
  const armlab::kin::ArmKinematics k(config);
  const armlab::host::InverseKinematics ik(config);
  const armlab::host::IkTarget t = world_target(k, pose);
  return pitch_range_deg > 0
             ? ik.solve_nearest_pitch(t, to_angles(current), pitch_range_deg * armlab::kPi / 180.0)
             : ik.solve(t, to_angles(current));
}

// A teach-and-repeat recording: waypoints (arm joint angles) and gripper events, in order.
struct TeachStep {
  std::vector<double> waypoint;  // [rad]; empty for a gripper event
  std::string gripper;           // "open" or "close"
};

void save_teach(const std::string& path, const armlab::ArmConfig& config,
                const std::vector<TeachStep>& steps) {
  YAML::Emitter e;
  e << YAML::Comment("armlab teach recording: arm joint angles [rad] and gripper events, in order");
  e << YAML::BeginMap << YAML::Key << "joints" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (std::size_t j = 0; j < config.arm_joint_count(); ++j) e << config.joints[j].name;
  e << YAML::EndSeq << YAML::Key << "steps" << YAML::Value << YAML::BeginSeq;
  for (const TeachStep& s : steps) {
    e << YAML::Flow << YAML::BeginMap;
    if (s.gripper.empty()) {
      e << YAML::Key << "waypoint" << YAML::Value << YAML::Flow << s.waypoint;
    } else {
      e << YAML::Key << "gripper" << YAML::Value << s.gripper;
    }
    e << YAML::EndMap;
  }
  e << YAML::EndSeq << YAML::EndMap;
  std::ofstream out(path);
  if (!out) throw armlab::Error(path + ": cannot write the recording");
  out << e.c_str() << "\n";
}

std::vector<TeachStep> load_teach(const std::string& path, const armlab::ArmConfig& config) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& ex) {
    throw armlab::Error(path + ": " + ex.what());
  }
  const std::size_t n = config.arm_joint_count();
  if (!root["joints"] || root["joints"].size() != n) {
    throw armlab::Error(path + ": joints must list the " + std::to_string(n) + " arm joints");
  }
  for (std::size_t j = 0; j < n; ++j) {
    if (root["joints"][j].as<std::string>() != config.joints[j].name) {
      throw armlab::Error(path + ": joints[" + std::to_string(j) + "] is '" +
                          root["joints"][j].as<std::string>() + "', expected '" +
                          config.joints[j].name + "'");
    }
  }
  std::vector<TeachStep> steps;
  const YAML::Node list = root["steps"];
  if (!list || !list.IsSequence() || list.size() == 0)
    throw armlab::Error(path + ": steps: expected a non-empty list");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string at = path + ": steps[" + std::to_string(i) + "]";
    TeachStep s;
    try {
      if (list[i]["waypoint"]) {
        s.waypoint = list[i]["waypoint"].as<std::vector<double>>();
        if (s.waypoint.size() != n)
          throw armlab::Error(at + ": " + std::to_string(s.waypoint.size()) + " angles, expected " +
                              std::to_string(n));
        for (std::size_t j = 0; j < n; ++j) {
          const armlab::JointConfig& jc = config.joints[j];
          if (!std::isfinite(s.waypoint[j]) || s.waypoint[j] < jc.lower ||
              s.waypoint[j] > jc.upper) {
            std::ostringstream m;
            m << at << ": " << jc.name << " " << s.waypoint[j] << " rad is outside " << jc.lower
              << ".." << jc.upper << " rad";
            throw armlab::Error(m.str());
          }
        }
      } else if (list[i]["gripper"]) {
        s.gripper = list[i]["gripper"].as<std::string>();
        if (s.gripper != "open" && s.gripper != "close")
          throw armlab::Error(at + ": gripper '" + s.gripper + "' must be open or close");
      } else {
        throw armlab::Error(at + ": expected 'waypoint' or 'gripper'");
      }
    } catch (const YAML::Exception& ex) {
      throw armlab::Error(at + ": " + ex.what());
    }
    steps.push_back(std::move(s));
  }
  return steps;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "armlab-host: the lab PC's side of the RX200 arm: kinematics and commands to "
      "armlab-controller"};
  app.require_subcommand(1);
  std::string config_path = armlab::default_config_path().string();
  std::string controller = "127.0.0.1:47600";
  bool as_json = false;
  app.add_option("--config", config_path, "Arm description (YAML)")->capture_default_str();
  app.add_option("--controller", controller, "armlab-controller address HOST:PORT")
      ->capture_default_str();
  app.add_flag("--json", as_json, "Print results as JSON");

  std::vector<double> fk_q;
  auto* fk =
      app.add_subcommand("fk", "Forward kinematics: tool pose for five joint angles (radians)");
  fk->add_option("joints", fk_q, "waist shoulder elbow wrist_angle wrist_rotate [rad]")
      ->required()
      ->expected(5);
  auto* state = app.add_subcommand(
      "state", "Print the arm's joint state and the controller's status (as an observer)");
  std::string torque_arg;
  auto* torque = app.add_subcommand("torque", "Torque on (hold) or off (move the arm by hand)");
  torque->add_option("on|off", torque_arg)->required()->check(CLI::IsMember({"on", "off"}));
  std::string gripper_arg;
  double effort = 0;
  auto* gripper = app.add_subcommand("gripper", "Open or close the gripper");
  gripper->add_option("open|close", gripper_arg)
      ->required()
      ->check(CLI::IsMember({"open", "close"}));
  gripper->add_option("--effort", effort, "Share of full PWM, 0..1 (0 = configured default)")
      ->check(CLI::Range(0.0, 1.0));
  auto* home = app.add_subcommand("home", "Move to the home pose (all joints 0)");
  auto* sleep = app.add_subcommand("sleep", "Move to the sleep pose");
  std::vector<double> move_q;
  std::vector<double> move_pose;
  double pitch_range = 0;
  auto* move = app.add_subcommand(
      "move", "Move to joint angles, or a tool pose, in the shortest time the limits allow");
  auto* move_joints =
      move->add_option("--joints", move_q, "waist shoulder elbow wrist_angle wrist_rotate [rad]")
          ->expected(5);
  auto* move_pose_opt =
      move->add_option(
              "--pose", move_pose,
              "X Y Z PITCH ROLL: tool point in the world frame [mm], grasp pitch below horizontal "
              "(90 = straight down) and roll (pointing down: the fingers' closing yaw) [deg]")
          ->expected(5);
  move_joints->excludes(move_pose_opt);
  bool move_line = false;
  move->add_flag("--line", move_line,
                 "With --pose: move the tool point along the straight line from where it is (a "
                 "descent or a lift; "
                 "the arm must already hold the target's pitch and roll)");
  move->add_option("--pitch-range", pitch_range,
                   "With --pose: accept the nearest reachable pitch within this many degrees")
      ->check(CLI::Range(0.0, 180.0));
  std::vector<double> ik_pose;
  auto* ik_cmd = app.add_subcommand(
      "ik", "Every joint solution for a tool pose (world frame, mm and degrees), best first");
  ik_cmd->add_option("pose", ik_pose, "X Y Z PITCH ROLL [mm, deg]")->required()->expected(5);
  ik_cmd
      ->add_option("--pitch-range", pitch_range,
                   "Accept the nearest reachable pitch within this many degrees")
      ->check(CLI::Range(0.0, 180.0));
  std::string record_path;
  double record_seconds = 0;
  double record_rate = 50;
  auto* record = app.add_subcommand(
      "record",
      "Record the joint angles to CSV (as an observer) until SIGINT/SIGTERM or --seconds");
  record->add_option("file", record_path, "CSV file to write: t,<joint>,... [s, rad]")->required();
  record->add_option("--seconds", record_seconds, "Stop after this long (0 = until stopped)")
      ->check(CLI::Range(0.0, 86400.0));
  record->add_option("--rate", record_rate, "Samples per second")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  std::string plot_csv, plot_png;
  auto* plot = app.add_subcommand("plot", "Plot a recording's joint angles against time as PNG");
  plot->add_option("csv", plot_csv, "Recording from 'record'")->required();
  plot->add_option("png", plot_png, "PNG to write")->required();
  std::string teach_path;
  auto* teach = app.add_subcommand("teach",
                                   "Teach mode: torque off; on standard input 'w' records a "
                                   "waypoint, 'open'/'close' a gripper event, 'q' saves");
  teach->add_option("file", teach_path, "YAML file to write")->required();
  std::string repeat_path;
  int cycles = 1;
  auto* repeat = app.add_subcommand(
      "repeat", "Replay a teach recording with torque on, through time-parameterised moves");
  repeat->add_option("file", repeat_path, "YAML file from 'teach'")->required();
  repeat->add_option("--cycles", cycles, "How many times")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  std::vector<double> pick_at, place_at;
  double block_yaw = 0, block_size = 25;
  auto* pick = app.add_subcommand(
      "pick", "Pick a cube: open, approach above, descend, close, lift (straight lines)");
  pick->add_option("top", pick_at, "X Y Z: the block's top-face centre, world frame [mm]")
      ->required()
      ->expected(3);
  auto* place = app.add_subcommand(
      "place", "Place the held cube: approach above, descend, open, retreat (straight lines)");
  place
      ->add_option("surface", place_at,
                   "X Y Z: where the block's bottom-face centre goes, world frame [mm] "
                   "(Z: the board 0, or the top of a stack)")
      ->required()
      ->expected(3);
  armlab::host::VisionArgs vision_args;
  vision_args.board = armlab::workspace::default_board_path().string();
  auto* calibrate = app.add_subcommand(
      "calibrate",
      "Camera extrinsics from the board's AprilTags (PnP on all tag corners), saved as YAML");
  auto* birdseye = app.add_subcommand(
      "birdseye", "Write a bird's-eye view of the board (homography from the calibration)");
  birdseye->add_option("png", vision_args.output, "Image to write")->required();
  birdseye->add_option("--scale", vision_args.px_per_mm, "Pixels per millimetre")
      ->check(CLI::Range(0.05, 20.0))
      ->capture_default_str();
  auto* detect = app.add_subcommand(
      "detect",
      "Detect the blocks in one frame: colour, size class, top-face centre, yaw and stack level "
      "in the world frame (a table in mm and degrees; --json: metres and radians)");
  for (auto* c : {calibrate, birdseye, detect}) {
    c->add_option("--camera", vision_args.camera, "Frames from armlab-hil --camera HOST:PORT");
    c->add_option("--folder", vision_args.folder, "Frames from a folder recorded with --record");
    c->add_option("--board", vision_args.board, "Board description (YAML)")->capture_default_str();
  }
  calibrate->add_option("--out", vision_args.calibration, "Calibration YAML to write");
  birdseye->add_option("--calibration", vision_args.calibration, "Calibration YAML (calibrate)")
      ->required();
  detect->add_option("--calibration", vision_args.calibration,
                     "Calibration YAML (calibrate --out) of the camera the frame comes from");
  detect->add_option("--annotate", vision_args.annotate,
                     "Write the frame with the detections and the tags drawn over it (PNG)");
  std::uint64_t detect_frame = 0;
  auto* detect_frame_opt = detect->add_option(
      "--frame", detect_frame, "With --folder: the recorded frame's index (default: the first)");
  detect->add_option(
      "--controller", vision_args.controller,
      "armlab-controller HOST:PORT to read the arm's joint angles and gripper from (as an "
      "observer, right after the frame) for the arm mask: the image of the arm's links and "
      "fingers (their boxes at those angles projected through the calibration, 1 cm margin) "
      "is left out, so that the arm and a block it holds are not reported as blocks; a block "
      "partly under the arm may then go unreported too. Keep the arm still. With --folder the "
      "angles recorded with the frame are used instead; with neither, nothing is masked");
  bool detect_json = false;
  detect->add_flag("--json", detect_json,
                   "Print {frame, blocks: [{x, y, z [m], yaw [rad], size, edge_mm, colour, level, "
                   "confidence, distractor}], tags, arm_mask, ...} as JSON");
  detect->add_option("--colours", vision_args.colours,
                     "Colour model YAML (calibrate-colours --out; default config/vision.yaml)");
  armlab::host::ColourArgs colour_args;
  auto* calibrate_colours = armlab::host::add_calibrate_colours(app, colour_args);
  armlab::host::IntrinsicsArgs intrinsics_args;
  auto* calibrate_intrinsics = app.add_subcommand(
      "calibrate-intrinsics",
      "Camera intrinsics (focal lengths, principal point, distortion) from checkerboard images, "
      "saved as YAML");
  calibrate_intrinsics
      ->add_option("--folder", intrinsics_args.folder,
                   "Checkerboard images: every *_colour.png (armlab-hil --render-checkerboards or "
                   "--record), else every .png/.jpg, in name order")
      ->required();
  calibrate_intrinsics
      ->add_option("--pattern", intrinsics_args.pattern,
                   "Inner corners per row x per column, COLSxROWS (10 x 7 squares: 9x6)")
      ->capture_default_str();
  calibrate_intrinsics->add_option("--square", intrinsics_args.square, "Edge of one square [m]")
      ->check(CLI::Range(1e-4, 1.0))
      ->capture_default_str();
  calibrate_intrinsics->add_option("--out", intrinsics_args.output, "Intrinsics YAML to write");
  calibrate_intrinsics->add_flag("--k3", intrinsics_args.free_k3,
                                 "Fit the radial term k3 too (wide-angle lenses; else k3 = 0)");
  calibrate_intrinsics->add_flag("--json", intrinsics_args.json, "Print results as JSON");
  std::string hil_endpoint = "127.0.0.1:47700";
  auto* world = app.add_subcommand(
      "world", "Print the twin's ground truth from armlab-hil: blocks, levels and event counts");
  world->add_option("--hil", hil_endpoint, "armlab-hil control interface HOST:PORT")
      ->capture_default_str();
  for (auto* c : {pick, place}) {
    c->add_option("--yaw", block_yaw, "The block's yaw, world frame [deg]")->capture_default_str();
    c->add_option("--size", block_size, "Cube edge [mm]")
        ->check(CLI::Range(10.0, 60.0))
        ->capture_default_str();
  }
  CLI11_PARSE(app, argc, argv);

  try {
    if (*ik_cmd) {
      const armlab::ArmConfig cfg = armlab::load_arm_config(config_path);
      const armlab::host::IkResult r = solve_pose(cfg, ik_pose, cfg.home, pitch_range);
      if (as_json) {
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
      } else {
        if (!r.note.empty()) std::cout << r.note << "\n";
        for (const auto& sol : r.solutions) {
          std::cout << std::fixed << std::setprecision(4)
                    << (sol.elbow_up ? "elbow up  " : "elbow down")
                    << (sol.waist_flipped ? ", flipped: " : ":          ");
          for (const double v : sol.q) std::cout << " " << std::setw(8) << v;
          std::cout << " rad\n";
        }
      }
      return 0;
    }
    if (*plot) {
      const armlab::host::JointRecording rec = armlab::host::read_recording(plot_csv);
      armlab::host::plot_recording(rec, plot_png);
      std::cout << (as_json
                        ? json{{"plot", plot_png}, {"samples", rec.time.size()}}.dump()
                        : "plotted " + std::to_string(rec.time.size()) + " samples to " + plot_png)
                << "\n";
      return 0;
    }
    vision_args.json = as_json;
    if (*calibrate) return armlab::host::run_calibrate(vision_args);
    intrinsics_args.json = intrinsics_args.json || as_json;  // before or after the subcommand
    if (*calibrate_intrinsics) return armlab::host::run_calibrate_intrinsics(intrinsics_args);
    if (*birdseye) return armlab::host::run_birdseye(vision_args);
    if (*calibrate_colours) return armlab::host::run_calibrate_colours(colour_args, as_json);
    if (*detect) {
      vision_args.json = vision_args.json || detect_json;  // before or after the subcommand
      if (detect_frame_opt->count() > 0) vision_args.frame = detect_frame;
      // The top-level --controller, when given, also names the arm's controller.
      if (vision_args.controller.empty() && app.get_option("--controller")->count() > 0)
        vision_args.controller = controller;
      vision_args.arm_config = config_path;
      return armlab::host::run_detect(vision_args);
    }
    const armlab::ArmConfig config = armlab::load_arm_config(config_path);
    if (*fk) {
      const armlab::kin::ArmKinematics k(config);
      const auto q = to_angles(fk_q);
      const json p = pose_json(k.fk_world(q), k.fk(q));
      if (as_json) {
        json out = p;
        out["model"] = k.model();
        out["tool_point"] = config.kinematics.tool_point;
        std::cout << out.dump() << "\n";
      } else {
        print_pose(p);
      }
      return 0;
    }
    if (*world) {
      const armlab::Endpoint hep = armlab::parse_endpoint(hil_endpoint, "--hil", false);
      armlab::host::HilClient h(hep.host, hep.port);
      const armlab::hil::v1::WorldState w = h.world();
      if (as_json) {
        json blocks = json::array();
        for (const auto& b : w.blocks()) {
          blocks.push_back({{"id", b.id()},
                            {"shape", b.shape()},
                            {"colour", b.colour()},
                            {"size_mm", b.size() * 1e3},
                            {"centre_mm", {b.x() * 1e3, b.y() * 1e3, b.z() * 1e3}},
                            {"yaw_deg", deg(b.yaw())},
                            {"level", b.level()},
                            {"held", b.held()},
                            {"off_board", b.off_board()},
                            {"support", b.support()}});
        }
        const auto& e = w.events();
        std::cout << json{{"blocks", blocks},
                          {"held", w.held()},
                          {"events",
                           {{"grasps", e.grasps()},
                            {"releases", e.releases()},
                            {"misses", e.misses()},
                            {"knocks", e.knocks()},
                            {"topples", e.topples()},
                            {"off_board", e.off_board()}}}}
                         .dump()
                  << "\n";
      } else {
        std::cout << std::fixed << std::setprecision(1);
        for (const auto& b : w.blocks()) {
          std::cout << "block " << b.id() << " " << b.colour() << " " << b.shape() << " "
                    << b.size() * 1e3 << " mm at (" << b.x() * 1e3 << ", " << b.y() * 1e3 << ", "
                    << b.z() * 1e3 << ") mm, yaw " << deg(b.yaw()) << " deg, "
                    << (b.held()         ? std::string("held")
                        : b.off_board()  ? std::string("off the board")
                        : b.level() == 0 ? std::string("on the board")
                                         : "level " + std::to_string(b.level()) + " on block " +
                                               std::to_string(b.support()))
                    << "\n";
        }
        const auto& e = w.events();
        std::cout << "events: " << e.grasps() << " grasps, " << e.releases() << " releases, "
                  << e.misses() << " misses, " << e.knocks() << " knocks, " << e.topples()
                  << " topples, " << e.off_board() << " off the board\n";
      }
      return 0;
    }
    const armlab::Endpoint ep = armlab::parse_endpoint(controller, "--controller", false);
    if (*state) {
      armlab::host::ControllerClient c(ep.host, ep.port, "armlab-host state", false);
      const pb::JointState s = c.state();
      const pb::ControllerStatus st = c.status();
      const armlab::kin::ArmKinematics k(config);
      std::vector<double> q;
      for (int i = 0; i < s.joints_size(); ++i) q.push_back(s.joints(i).position());
      if (as_json) {
        json j;
        j["lifecycle"] = pb::ControllerStatus::Lifecycle_Name(st.lifecycle());
        j["age_s"] = s.age();
        for (const auto& js : s.joints())
          j["joints"][js.name()] = {
              {"position", js.position()}, {"velocity", js.velocity()}, {"effort", js.effort()}};
        j["tool"] = pose_json(k.fk_world(to_angles(q)), k.fk(to_angles(q)));
        std::cout << j.dump() << "\n";
      } else {
        std::cout << "controller " << pb::ControllerStatus::Lifecycle_Name(st.lifecycle())
                  << ", data age " << s.age() * 1e3 << " ms\n";
        for (const auto& js : s.joints()) {
          std::cout << "  " << std::setw(13) << std::left << js.name() << std::right << std::fixed
                    << std::setprecision(4) << std::setw(9) << js.position() << " rad "
                    << std::setw(8) << js.velocity() << " rad/s\n";
        }
        print_pose(pose_json(k.fk_world(to_angles(q)), k.fk(to_angles(q))));
      }
      return 0;
    }
    if (*record) {
      std::signal(SIGINT, on_signal);
      std::signal(SIGTERM, on_signal);
      armlab::host::ControllerClient c(ep.host, ep.port, "armlab-host record", false);
      c.set_stream_rate(record_rate);
      std::ofstream out(record_path);
      if (!out) throw armlab::Error(record_path + ": cannot write");
      pb::JointState s = c.next_state(std::chrono::milliseconds(2000));
      out << "t";
      for (const auto& j : s.joints()) out << "," << j.name();
      out << "\n";
      const std::int64_t t0 = s.stamp_ns();
      std::int64_t last = -1;
      std::size_t rows = 0;
      while (!g_stop.load() && (record_seconds <= 0 ||
                                static_cast<double>(s.stamp_ns() - t0) * 1e-9 < record_seconds)) {
        if (s.stamp_ns() != last) {
          last = s.stamp_ns();
          out << std::setprecision(6) << static_cast<double>(s.stamp_ns() - t0) * 1e-9;
          for (const auto& j : s.joints()) out << "," << std::setprecision(6) << j.position();
          out << "\n";
          ++rows;
        }
        try {
          s = c.next_state(std::chrono::milliseconds(500));
        } catch (const armlab::IoError&) {
          if (!c.connected()) break;  // the controller went away: keep what we have
        }
      }
      out.flush();
      std::cout << (as_json ? json{{"recorded", record_path}, {"samples", rows}}.dump()
                            : "recorded " + std::to_string(rows) + " samples to " + record_path)
                << std::endl;
      return 0;
    }
    armlab::host::ControllerClient c(ep.host, ep.port, "armlab-host", true);
    if (*torque) {
      c.set_torque(torque_arg == "on");
      std::cout << (as_json ? json{{"torque", torque_arg}}.dump() : "torque " + torque_arg) << "\n";
      return 0;
    }
    if (*gripper) {
      if (c.status().lifecycle() == pb::ControllerStatus::TORQUE_OFF) c.set_torque(true);
      if (gripper_arg == "open")
        c.gripper_open(effort);
      else
        c.gripper_close(effort);
      std::cout << (as_json ? json{{"gripper", gripper_arg}}.dump() : "gripper " + gripper_arg)
                << "\n";
      return 0;
    }
    if (*teach) {
      c.set_torque(false);
      std::vector<TeachStep> steps;
      std::cout << "teach: torque off; move the arm by hand. 'w' = waypoint, 'open' / 'close' = "
                   "gripper, 'q' = save"
                << std::endl;
      std::string line;
      while (std::getline(std::cin, line)) {
        if (line == "q" || line == "quit" || line == "save") break;
        if (line == "w" || line == "waypoint") {
          TeachStep s;
          s.waypoint = present_joints(c, config.arm_joint_count());
          const auto index = std::count_if(steps.begin(), steps.end(),
                                           [](const TeachStep& t) { return t.gripper.empty(); });
          std::cout << "teach: waypoint " << index << ":";
          for (const double v : s.waypoint)
            std::cout << " " << std::fixed << std::setprecision(4) << v;
          std::cout << std::endl;
          steps.push_back(std::move(s));
        } else if (line == "open" || line == "close") {
          steps.push_back({{}, line});
          std::cout << "teach: gripper " << line << std::endl;
        } else if (!line.empty()) {
          std::cout << "teach: '" << line << "' is not a command (w, open, close, q)" << std::endl;
        }
      }
      if (steps.empty())
        throw armlab::Error("teach: nothing recorded; " + teach_path + " not written");
      save_teach(teach_path, config, steps);
      std::cout << (as_json ? json{{"teach", teach_path}, {"steps", steps.size()}}.dump()
                            : "teach: saved " + std::to_string(steps.size()) + " steps to " +
                                  teach_path)
                << std::endl;
      return 0;
    }
    if (*repeat) {
      const std::vector<TeachStep> steps = load_teach(repeat_path, config);
      if (c.status().lifecycle() == pb::ControllerStatus::TORQUE_OFF) c.set_torque(true);
      for (int k = 1; k <= cycles; ++k) {
        std::cout << "repeat: cycle " << k << " of " << cycles << std::endl;
        for (std::size_t i = 0; i < steps.size(); ++i) {
          const TeachStep& s = steps[i];
          if (s.gripper.empty()) {
            const int rc = move_to(c, config, s.waypoint, as_json, "waypoint " + std::to_string(i));
            if (rc != 0) return rc;
          } else {
            if (s.gripper == "open")
              c.gripper_open();
            else
              c.gripper_close();
            std::cout << "repeat: gripper " << s.gripper << std::endl;
            std::this_thread::sleep_for(std::chrono::milliseconds(600));  // the fingers' travel
          }
        }
      }
      return 0;
    }
    if (*pick || *place) {
      if (c.status().lifecycle() == pb::ControllerStatus::TORQUE_OFF) c.set_torque(true);
      const armlab::host::PickPlacePlanner planner(config);
      const armlab::kin::JointAngles current =
          to_angles(present_joints(c, config.arm_joint_count(), true));
      const double yaw = block_yaw * armlab::kPi / 180.0;
      const double size = block_size * 1e-3;
      armlab::host::PickPlacePlan plan;
      if (*pick) {
        armlab::host::PickTarget t;
        t.top_centre = Eigen::Vector3d(pick_at[0], pick_at[1], pick_at[2]) * 1e-3;
        t.yaw = yaw;
        t.size = size;
        plan = planner.pick(current, t);
      } else {
        armlab::host::PlaceTarget t;
        t.surface = Eigen::Vector3d(place_at[0], place_at[1], place_at[2]) * 1e-3;
        t.yaw = yaw;
        plan = planner.place(current, t, size);
      }
      const char* what = *pick ? "pick" : "place";
      if (!plan.note.empty() && !as_json) std::cout << what << ": " << plan.note << "\n";
      json steps = json::array();
      armlab::host::execute_plan(c, config, plan, [&](const armlab::host::StepReport& r) {
        const double opening = 2 * (config.finger_offset(r.gripper) - config.gripper.pad_thickness);
        const bool gripper_step = r.step->kind != armlab::host::PlanStep::Kind::kMove;
        if (as_json) {
          json j{{"step", r.step->label}, {"state", r.state}};
          if (gripper_step)
            j["opening_mm"] = opening * 1e3;
          else
            j["duration_s"] = r.step->move.duration;
          steps.push_back(j);
        } else {
          std::cout << what << ": " << r.step->label << " " << r.state << std::setprecision(3);
          if (gripper_step)
            std::cout << " (pads " << opening * 1e3 << " mm apart)";
          else
            std::cout << " in " << r.step->move.duration << " s";
          std::cout << std::endl;
        }
      });
      if (as_json) {
        std::cout << json{{what, "SUCCEEDED"},
                          {"pitch_deg", deg(plan.pitch)},
                          {"note", plan.note},
                          {"motion_time_s", plan.motion_time},
                          {"steps", steps}}
                         .dump()
                  << "\n";
      }
      return 0;
    }
    if (*home) return move_to(c, config, config.home, as_json, "home");
    if (*sleep) return move_to(c, config, config.sleep, as_json, "sleep");
    if (*move) {
      if (move_pose.empty() && move_q.empty()) throw armlab::Error("move: give --joints or --pose");
      if (!move_pose.empty()) {
        if (c.status().lifecycle() == pb::ControllerStatus::TORQUE_OFF) c.set_torque(true);
        const std::vector<double> current = present_joints(c, config.arm_joint_count(), true);
        if (move_line) {
          const armlab::kin::ArmKinematics k(config);
          armlab::host::IkTarget t = world_target(k, move_pose);
          // Keep the roll the arm has (the cube fold picked it when it got there).
          const armlab::host::IkResult here = armlab::host::InverseKinematics(config).solve(
              {k.fk(to_angles(current)).translation(), t.pitch, t.roll, true}, to_angles(current));
          t.roll = here.solutions.front().roll;
          t.fold_cube_symmetry = false;
          const armlab::host::CartesianPlanner planner(config);
          armlab::host::TimedMove m = planner.line(current, t);
          if (m.trajectory.points.empty()) return 0;
          m.trajectory.goal_tolerance = 0.003;
          const auto res = c.execute(
              m.trajectory, std::chrono::milliseconds(static_cast<long>(m.duration * 1000) + 5000));
          if (as_json) {
            std::cout << json{{"move", "line"},
                              {"state", res.state},
                              {"reason", res.reason},
                              {"duration_s", m.duration}}
                             .dump()
                      << "\n";
          } else {
            std::cout << "line: " << res.state
                      << (res.reason.empty() ? "" : " (" + res.reason + ")") << " in "
                      << std::setprecision(3) << m.duration << " s\n";
          }
          return res.succeeded ? 0 : 3;
        }
        const armlab::host::IkResult r = solve_pose(config, move_pose, current, pitch_range);
        if (!r.note.empty() && !as_json) std::cout << r.note << "\n";
        const auto& q = r.solutions.front().q;
        return move_to(c, config, std::vector<double>(q.begin(), q.end()), as_json, "move");
      }
      return move_to(c, config, move_q, as_json, "move");
    }
  } catch (const armlab::host::CommandRejected& e) {
    std::cerr << "armlab-host: the controller refused: " << e.what() << "\n";
    return 2;
  } catch (const armlab::Error& e) {
    std::cerr << "armlab-host: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
