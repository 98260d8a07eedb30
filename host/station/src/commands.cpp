// The station's commands as a table, name -> handler: the jobs (moves, reboot, teach and
// repeat, calibrate, pick, place, click, contest) and the commands that answer at once
// (torque, gripper, faults, stop, the emergency stop's reset, teach's steps, the twin's panel).
// Each handler checks its body, naming what is wrong, and calls the operation of host/ops the
// command line calls.
#include <spdlog/spdlog.h>

#include <cmath>

#include "armlab/common/contests.hpp"
#include "armlab/common/endpoint.hpp"
#include "armlab/host/clients/hil_client.hpp"
#include "armlab/host/ops/cell_ops.hpp"
#include "armlab/host/ops/move.hpp"
#include "armlab/host/ops/pick_place.hpp"
#include "armlab/host/ops/teach.hpp"
#include "armlab/host/score/score.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "controller.pb.h"
#include "hil.pb.h"
#include "jobs_impl.hpp"
#include "rules.hpp"

namespace armlab::host::station {

namespace {

namespace pb = armlab::controller::v1;
using Impl = Jobs::Impl;

// [u, v]: two finite numbers, image column and row [px].
cv::Point2d pixel_of(const json& body, const std::string& key) {
  if (!body.contains(key) || !body[key].is_array() || body[key].size() != 2 ||
      !body[key][0].is_number() || !body[key][1].is_number())
    throw Error(key + ": give [u, v], two numbers (image column and row)");
  for (const auto& v : body[key])
    if (!std::isfinite(v.get<double>()))
      throw Error(key + ": " + v.dump() + " is not a finite number");
  return {body[key][0].get<double>(), body[key][1].get<double>()};
}

// `n` finite numbers under `key`; the errors are prefixed with `command`.
std::vector<double> numbers(const json& body, const std::string& key, std::size_t n,
                            const std::string& what, const std::string& command) {
  if (!body.contains(key) || !body[key].is_array() || body[key].size() != n)
    throw Error(command + ": give " + key + ": " + std::to_string(n) + " " + what);
  std::vector<double> out;
  for (const auto& v : body[key]) {
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      throw Error(command + ": " + key + ": " + v.dump() + " is not a finite number");
    out.push_back(v.get<double>());
  }
  return out;
}

json move_job(Impl& s, const std::string& name, std::vector<double> goal, double seconds) {
  return s.start(name, [&s, name, goal = std::move(goal), seconds] {
    return ops::to_json(
        ops::move_joints(s.client, s.options.config, goal, name, seconds, s.hooks(name)));
  });
}

json jog(Impl& s, const json& body) {
  const std::size_t n = s.options.config.arm_joint_count();
  std::vector<double> goal = numbers(body, "joints", n, "angles [rad]", "jog");
  const double seconds = number(body, "seconds", 0, 60, 0.0);
  (void)s.planner.plan({goal, goal});  // the limits, named, before the job starts
  return move_job(s, "jog", std::move(goal), seconds);
}

json home(Impl& s, const json&) {
  return move_job(s, "home", s.options.config.home, 0);
}

json sleep_pose(Impl& s, const json&) {
  return move_job(s, "sleep", s.options.config.sleep, 0);
}

json reboot(Impl& s, const json& body) {
  const auto id = static_cast<std::uint8_t>(number(body, "id", 1, 252));
  if (s.options.config.servo(id) == nullptr)
    throw Error("reboot: servo " + std::to_string(id) + " is not on the arm");
  return s.start("reboot", [&s, id] {
    s.client.reboot_servo(id);
    return json{{"rebooted", id}};
  });
}

json teach_repeat(Impl& s, const json& body) {
  const int cycles = static_cast<int>(number(body, "cycles", 1, 1000, 1.0));
  std::vector<TeachStep> recording;
  {
    const std::lock_guard lock(s.mutex);
    recording = s.teach.steps();
  }
  if (recording.empty()) throw Error("teach-repeat: nothing taught (record waypoints first)");
  return s.start("teach-repeat", [&s, cycles, recording] {
    return ops::to_json(
        ops::repeat(s.client, s.options.config, recording, cycles, s.hooks("repeat")));
  });
}

json calibrate(Impl& s, const json&) {
  return s.start("calibrate", [&s] {
    const auto c = s.calibrated(true);
    return json{{"reprojection_rms_px", c->reprojection_rms}, {"tags_used", c->tags_used}};
  });
}

// {at_mm: [x, y, z], yaw_deg, size_mm}: pick, the block's top-face centre; place, where its
// bottom face's centre goes (world frame).
json pick_place(Impl& s, const json& body, bool pick) {
  const char* name = pick ? "pick" : "place";
  ops::PickPlaceRequest req;
  req.pick = pick;
  const std::vector<double> at = numbers(body, "at_mm", 3, "numbers, X Y Z [mm] world frame", name);
  req.at = Eigen::Vector3d(at[0], at[1], at[2]) * 1e-3;
  req.yaw = number(body, "yaw_deg", -360, 360, 0.0) * kPi / 180.0;
  req.size = number(body, "size_mm", 10, 60, 25.0) * 1e-3;
  return s.start(name, [&s, req, name] {
    return ops::to_json(ops::pick_place(s.client, s.options.config, req, s.hooks(name)));
  });
}

json pick(Impl& s, const json& body) {
  return pick_place(s, body, true);
}

json place(Impl& s, const json& body) {
  return pick_place(s, body, false);
}

json click(Impl& s, const json& body) {
  ops::ClickRequest req{pixel_of(body, "grab"), std::nullopt};
  if (body.contains("drop") && !body["drop"].is_null()) req.drop = pixel_of(body, "drop");
  return s.start("click", [&s, req] {
    const auto cal = s.calibrated(false);
    const task::ClickResult r =
        ops::click(s.client, s.options.config, s.cell_options(cal.get()), req, s.hooks("cell"));
    return ops::to_json(r, req);
  });
}

ops::ContestRequest contest_request(const Impl& s, const json& body) {
  ops::ContestRequest req;
  req.contest = contest::parse_contest(text(body, "name"));
  req.level = static_cast<int>(number(body, "level", 1, 3, 1.0));
  contest::check_level(req.contest, req.level);
  req.budget = number(body, "budget", 0, 3600, 0.0);
  req.blocks = static_cast<int>(number(body, "blocks", 0, 64, 0.0));
  req.hil = s.options.hil;
  return req;
}

// The score so far from the twin's truth, after a step that changes the board (a place
// checked, a block given up): {total, time_s}; nullopt without a twin or when it cannot say.
std::optional<json> score_so_far(const ops::ContestRequest& req, const task::CellOptions& o,
                                 const task::Event& e) {
  if (req.hil.empty() || (e.kind != "landed" && e.kind != "off-target" && e.kind != "give-up"))
    return std::nullopt;
  try {
    const Endpoint ep = parse_endpoint(req.hil, "--hil", false);
    HilClient hil(ep.host, ep.port);
    const task::ScoreReport r = task::score(req.contest, req.level, hil.world(), e.time, o.board);
    return json{{"total", r.total}, {"points", r.points}, {"full", r.full}, {"time_s", e.time}};
  } catch (const std::exception& x) {
    spdlog::debug("station: the score so far: {}", x.what());
    return std::nullopt;
  }
}

json run_contest(Impl& s, const ops::ContestRequest& req) {
  const auto cal = s.calibrated(false);
  task::CellOptions o = s.cell_options(cal.get());
  const ops::ContestPlanned planned = ops::plan_contest(s.options.config, o, req);
  for (const std::string& line : ops::tower_text(planned)) s.log.add("contest", line);
  s.log.add("contest", std::string(contest::to_string(req.contest)) + " level " +
                           std::to_string(req.level) + ": time budget " +
                           std::to_string(static_cast<int>(planned.time_budget)) + " s");
  const ops::ContestResult r = ops::run_contest(s.client, s.options.config, o, req, planned,
                                                s.hooks("cell"), [&](const task::Event& e) {
                                                  json data{{"t", e.time}, {"event", e.kind}};
                                                  if (const auto so_far = score_so_far(req, o, e))
                                                    data["score"] = *so_far;
                                                  s.log.add("contest", e.text, std::move(data));
                                                });
  // Recalibrations during the run stay.
  s.calibration.set(std::make_shared<const vision::Calibration>(r.calibration));
  return ops::to_json(req, r);
}

json contest_job(Impl& s, const json& body) {
  const ops::ContestRequest req = contest_request(s, body);
  return s.start("contest", [&s, req] { return run_contest(s, req); });
}

// --- the commands that answer at once ---------------------------------------------------

json torque(Impl& s, const json& body) {
  if (!body.contains("on") || !body["on"].is_boolean())
    throw Error("torque: give {\"on\": true} or {\"on\": false}");
  s.client.set_torque(body["on"].get<bool>());
  if (!body["on"].get<bool>()) {
    const std::lock_guard lock(s.mutex);
    s.homed = false;  // the arm may be moved by hand now
  }
  return json{{"torque", body["on"]}};
}

json gripper(Impl& s, const json& body) {
  const std::string a = text(body, "action");
  if (a == "open")
    s.client.gripper_open();
  else if (a == "close")
    s.client.gripper_close();
  else
    throw Error("gripper: action " + quote(a) + " is not open or close");
  return json{{"gripper", a}};
}

json clear_fault(Impl& s, const json&) {
  s.client.clear_fault();
  return json{{"lifecycle", pb::ControllerStatus::Lifecycle_Name(s.client.status().lifecycle())}};
}

json stop(Impl& s, const json&) {
  s.stop_requested = true;
  s.client.stop();
  return json{{"stopped", true}};
}

// The controller latches an emergency stop (from the page or anyone else) until this reset:
// the station holds the command lock, so its commander may clear it. A job the stop ended
// stays ended (stop_requested holds until the next job starts).
json reset_emergency_stop(Impl& s, const json&) {
  const std::string reason = s.client.status().estop_reason();
  s.client.reset_emergency_stop();
  s.log.add("emergency-stop", "emergency stop reset" +
                                  (reason.empty() ? std::string() : " (was: " + reason + ")") +
                                  ": the arm holds where it is and takes commands again");
  return json{{"estop_latched", false}};
}

json teach_start(Impl& s, const json&) {
  const std::lock_guard lock(s.mutex);
  s.idle_or_busy("teach");
  s.teach.start();
  s.homed = false;
  s.log.add("teach", "teach: torque off; move the arm by hand and record waypoints");
  return json{{"steps", 0}};
}

json teach_waypoint(Impl& s, const json&) {
  const std::lock_guard lock(s.mutex);
  s.idle_or_busy("teach");
  const TeachStep& step = s.teach.waypoint();
  s.log.add("teach", "waypoint recorded", json{{"joints", step.waypoint}});
  return json{{"steps", s.teach.steps().size()}, {"waypoint", step.waypoint}};
}

json teach_gripper(Impl& s, TeachStep::Kind kind) {
  const std::lock_guard lock(s.mutex);
  s.idle_or_busy("teach");
  s.teach.gripper(kind);
  return json{{"steps", s.teach.steps().size()}};
}

json teach_open(Impl& s, const json&) {
  return teach_gripper(s, TeachStep::Kind::kOpen);
}

json teach_close(Impl& s, const json&) {
  return teach_gripper(s, TeachStep::Kind::kClose);
}

json teach_steps(Impl& s, const json&) {
  const std::lock_guard lock(s.mutex);
  return json{{"steps", ops::steps_json(s.teach.steps())}};
}

json teach_save(Impl& s, const json& body) {
  const std::string file = text(body, "name", std::string("taught"));
  if (!ops::plain_name(file))
    throw Error("teach-save: name " + quote(file) + " must be 1 to 64 letters, digits, _ or -");
  const std::lock_guard lock(s.mutex);
  if (s.teach.steps().empty()) throw Error("teach-save: nothing recorded yet");
  const std::filesystem::path path = s.options.teach_dir / (file + ".yaml");
  s.teach.save(path.string());
  s.log.add("teach",
            "saved " + std::to_string(s.teach.steps().size()) + " steps to " + path.string());
  return json{{"path", path.string()}, {"steps", s.teach.steps().size()}};
}

HilClient twin(const Impl& s, const std::string& name) {
  if (s.options.hil.empty()) throw Error(name + ": the station has no twin (start it with --hil)");
  const Endpoint ep = parse_endpoint(s.options.hil, "--hil", false);
  return HilClient(ep.host, ep.port);
}

json twin_back_drive(Impl& s, const json& body) {
  HilClient hil = twin(s, "twin-back-drive");
  const std::string joint = text(body, "joint");
  const JointConfig* j = s.options.config.joint(joint);
  if (j == nullptr) throw Error("twin-back-drive: " + quote(joint) + " is not a joint of the arm");
  const double q = number(body, "position", j->lower, j->upper);
  const double v = number(body, "velocity", 0.01, 10, 1.0);
  hil.back_drive(joint, q, v);
  return json{{"joint", joint}, {"position", q}};
}

json twin_contest(Impl& s, const json& body) {
  HilClient hil = twin(s, "twin-contest");
  const std::string c = text(body, "name");
  const int level = static_cast<int>(number(body, "level", 1, 3, 1.0));
  const auto seed = static_cast<std::uint64_t>(number(body, "seed", 0, 1e9, 1.0));
  const auto w = hil.load_contest_scene(c, level, seed);
  s.log.add("twin", "the twin's board set to " + c + " level " + std::to_string(level) + " seed " +
                        std::to_string(seed));
  return json{{"blocks", w.blocks_size()}};
}

// Outside Impl: there the names would find Jobs' own members (stop) first.
const std::vector<Impl::Command>& commands_table() {
  static const std::vector<Impl::Command> commands{
      {"jog", true, jog},
      {"home", true, home},
      {"sleep", true, sleep_pose},
      {"reboot", true, reboot},
      {"teach-repeat", true, teach_repeat},
      {"calibrate", true, calibrate},
      {"pick", true, pick},
      {"place", true, place},
      {"click", true, click},
      {"contest", true, contest_job},
      {"torque", false, torque},
      {"gripper", false, gripper},
      {"clear-fault", false, clear_fault},
      {"stop", false, stop},
      {"reset-emergency-stop", false, reset_emergency_stop},
      {"teach-start", false, teach_start},
      {"teach-waypoint", false, teach_waypoint},
      {"teach-open", false, teach_open},
      {"teach-close", false, teach_close},
      {"teach-save", false, teach_save},
      {"teach-steps", false, teach_steps},
      {"twin-back-drive", false, twin_back_drive},
      {"twin-contest", false, twin_contest},
  };
  return commands;
}

}  // namespace

json twin_board(const StationOptions& options) {
  if (options.hil.empty()) throw Error("the station has no twin (start it with --hil)");
  const Endpoint ep = parse_endpoint(options.hil, "--hil", false);
  HilClient hil(ep.host, ep.port);
  const auto w = hil.world();
  const bool contest = w.has_contest() && !w.contest().contest().empty();
  const auto mm = [](double v) { return std::round(v * 1e4) / 10; };
  json truth = json::array();
  for (const auto& b : w.blocks())
    truth.push_back(json{{"id", b.id()},
                         {"colour", b.colour()},
                         {"size_mm", mm(b.size())},
                         {"centre_mm", {mm(b.x()), mm(b.y()), mm(b.z())}},
                         {"yaw_deg", std::round(b.yaw() * 1800 / kPi) / 10}});
  return json{{"contest", contest ? w.contest().contest() : std::string()},
              {"level", contest ? w.contest().level() : 0},
              {"seed", contest ? w.contest().seed() : 0},
              {"blocks", w.blocks_size()},
              {"truth", std::move(truth)}};
}

const std::vector<Jobs::Impl::Command>& Jobs::Impl::table() {
  return commands_table();
}

}  // namespace armlab::host::station
