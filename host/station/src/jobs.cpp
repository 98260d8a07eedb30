// The station's jobs and its immediate commands: moves, reboot, teach and repeat, camera
// calibration, click to grab/drop and contests (through the task layer), the twin's
// back-driving when there is a twin.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>

#include "armlab/common/contests.hpp"
#include "armlab/common/endpoint.hpp"
#include "armlab/common/workspace.hpp"
#include "armlab/host/clients/hil_client.hpp"
#include "armlab/host/motion/planner.hpp"
#include "armlab/host/task/cell.hpp"
#include "armlab/host/task/click.hpp"
#include "armlab/host/score/score.hpp"
#include "armlab/host/task/sequencer.hpp"
#include "armlab/host/task/tower.hpp"
#include "armlab/host/motion/teach_file.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "armlab/host/vision/colour_model.hpp"
#include "armlab/host/vision/frame_source.hpp"
#include "controller.pb.h"
#include "core.hpp"
#include "hil.pb.h"

namespace armlab::host::station {

namespace {

namespace pb = armlab::controller::v1;

// A gripper event's travel before a repeat goes on (as armlab-host repeat waits).
constexpr auto kGripperTravel = std::chrono::milliseconds(600);

const std::vector<std::string> kJobs{"jog",          "home",      "sleep", "reboot",
                                     "teach-repeat", "calibrate", "click", "contest"};
const std::vector<std::string> kImmediate{
    "torque",     "gripper",     "clear-fault", "stop",        "teach-start",     "teach-waypoint",
    "teach-open", "teach-close", "teach-save",  "teach-steps", "twin-back-drive", "twin-contest"};

json pixel_of(const json& body, const std::string& key) {
  if (!body.contains(key) || !body[key].is_array() || body[key].size() != 2 ||
      !body[key][0].is_number() || !body[key][1].is_number())
    throw Error(key + ": give [u, v], two numbers (image column and row)");
  for (const auto& v : body[key])
    if (!std::isfinite(v.get<double>()))
      throw Error(key + ": " + v.dump() + " is not a finite number");
  return body[key];
}

}  // namespace

double number(const json& body, const std::string& key, double lo, double hi,
              std::optional<double> fallback) {
  if (!body.is_object() || !body.contains(key) || body[key].is_null()) {
    if (fallback) return *fallback;
    throw Error(key + ": missing (a number in " + std::to_string(lo) + ".." + std::to_string(hi) +
                ")");
  }
  if (!body[key].is_number()) throw Error(key + ": " + body[key].dump() + " is not a number");
  const double v = body[key].get<double>();
  if (!std::isfinite(v)) throw Error(key + ": " + body[key].dump() + " is not a finite number");
  if (v < lo || v > hi)
    throw Error(key + ": " + body[key].dump() + " is outside " + std::to_string(lo) + ".." +
                std::to_string(hi));
  return v;
}

std::string text(const json& body, const std::string& key, std::optional<std::string> fallback) {
  if (!body.is_object() || !body.contains(key) || body[key].is_null()) {
    if (fallback) return *fallback;
    throw Error(key + ": missing (a string)");
  }
  if (!body[key].is_string()) throw Error(key + ": " + body[key].dump() + " is not a string");
  return body[key].get<std::string>();
}

struct Jobs::Impl {
  Impl(const StationOptions& o, ControllerClient& c, EventLog& l, CalibrationStore& cal, Views& v)
      : options(o), client(c), log(l), calibration(cal), views(v), planner(o.config) {}

  const StationOptions& options;
  ControllerClient& client;
  EventLog& log;
  CalibrationStore& calibration;
  Views& views;
  JointPlanner planner;

  mutable std::mutex mutex;  // guards below
  std::condition_variable wake;
  std::string running;  // the job's name; empty: none
  std::uint64_t job_id = 0;
  Clock::time_point started;
  std::function<json()> pending;
  json last = nullptr;
  bool stopping = false;
  std::atomic<bool> stop_requested{false};
  std::vector<TeachStep> steps;  // teach mode's recording
  std::thread worker;

  void work() {
    std::unique_lock lock(mutex);
    while (true) {
      wake.wait(lock, [&] { return stopping || pending; });
      if (stopping) return;
      auto job = std::move(pending);
      pending = nullptr;
      const std::string name = running;
      const std::uint64_t id = job_id;
      lock.unlock();
      json result{{"name", name}, {"id", id}};
      try {
        result["result"] = job();
        result["ok"] = !result["result"].contains("ok") || result["result"]["ok"].get<bool>();
      } catch (const std::exception& e) {
        result["ok"] = false;
        result["error"] = e.what();
      }
      result["seconds"] = std::chrono::duration<double>(Clock::now() - started).count();
      const std::string text = outcome(name, result);  // before the copy: it marks result
      log.add("job", text, result);
      lock.lock();
      last = result;
      running.clear();
    }
  }

  // The log's line for a job that ended: done; stopped (an emergency stop or Stop ended it,
  // which is what the person asked for, not a failure); or failed, with the error or the
  // motion's reason. Marks `result` "stopped" for the page.
  std::string outcome(const std::string& name, json& result) const {
    if (result["ok"].get<bool>()) return name + ": done";
    if (stop_requested) {
      result["stopped"] = true;
      return name + ": stopped";
    }
    std::string why;
    if (result.contains("error")) {
      why = result["error"].get<std::string>();
    } else if (result.contains("result") && result.at("result").is_object()) {
      const json& r = result.at("result");
      if (r.contains("reason") && r.at("reason").is_string())
        why = r.at("reason").get<std::string>();
    }
    return name + ": failed" + (why.empty() ? std::string() : " (" + why + ")");
  }

  json start(const std::string& name, std::function<json()> job) {
    const std::lock_guard lock(mutex);
    if (!running.empty())
      throw Busy("busy: " + running +
                 " is running; wait for it to end, or press the emergency stop");
    running = name;
    job_id += 1;
    started = Clock::now();
    stop_requested = false;
    pending = std::move(job);
    log.add("job", name + ": started", json{{"name", name}, {"id", job_id}});
    wake.notify_all();
    return json{{"job", name}, {"id", job_id}};
  }

  // A joint move in the shortest time the limits allow, or in `seconds` when longer.
  json move_to(const std::vector<double>& goal, double seconds, const std::string& what) {
    torque_on_if_off(client);
    const auto from = present_joints(client, options.config.arm_joint_count(), true);
    TimedMove m = planner.plan({from, goal});
    m.trajectory.goal_tolerance = 0.003;
    if (m.trajectory.points.empty())
      return json{{"move", what}, {"state", "SUCCEEDED"}, {"seconds", 0}};
    if (seconds > m.duration) {
      // Stretch in time: the same path, velocities scaled down.
      const double k = seconds / m.duration;
      for (TrajectoryPoint& p : m.trajectory.points) {
        p.time_from_start *= k;
        for (double& v : p.velocities) v /= k;
        for (double& a : p.accelerations) a /= k * k;
      }
      m.duration = seconds;
    }
    const auto r = client.execute(
        m.trajectory, std::chrono::milliseconds(static_cast<long>(m.duration * 1000) + 5000));
    return json{{"move", what},          {"ok", r.succeeded},
                {"state", r.state},      {"reason", r.reason},
                {"seconds", m.duration}, {"max_tracking_error_rad", r.max_tracking_error}};
  }

  task::CellOptions cell_options(const vision::Calibration* cal) const {
    task::CellOptions o;
    o.camera = options.camera;
    o.motion.approach_height = 0.04;
    o.board = workspace::load_board(options.board);
    o.colours = vision::load_colour_model(
        options.colours.empty() ? vision::default_colour_model_path() : options.colours);
    if (cal) o.calibration = *cal;
    return o;
  }

  task::Cell::Say say() {
    return [this](const std::string& s) { log.add("cell", s); };
  }

  // The calibration, or one made now from a frame taken at the look pose.
  std::shared_ptr<const vision::Calibration> calibrated(bool again) {
    auto cal = calibration.get();
    if (cal && !again) return cal;
    task::Cell cell(client, options.config, cell_options(nullptr), say());
    cell.go_to_look_pose();
    cell.wait_until_still();
    vision::TwinFrameSource source(options.camera);
    const auto frame = source.next();
    if (!frame) throw IoError("camera " + options.camera + ": no frame to calibrate from");
    auto made = std::make_shared<const vision::Calibration>(vision::calibrate_extrinsics(
        frame->colour, workspace::load_board(options.board), frame->intrinsics));
    calibration.set(made);
    return made;
  }

  json contest(const json& body) {
    const contest::Contest c = contest::parse_contest(text(body, "name"));
    const int level = static_cast<int>(number(body, "level", 1, 3, 1.0));
    contest::check_level(c, level);
    const double budget = number(body, "budget", 0, 3600, 0.0);
    const int blocks = static_cast<int>(number(body, "blocks", 0, 64, 0.0));
    torque_on_if_off(client);
    const auto cal = calibrated(false);
    task::CellOptions o = cell_options(cal.get());
    task::PlanOptions po;
    po.fingers = task::finger_shape(options.config);
    po.blocks = blocks;
    if (c == contest::Contest::kToTheSky) {
      const task::StackBound bound = task::plan_tower(options.config, blocks, o, po);
      log.add("contest", "to-the-sky: the arm can build " + std::to_string(bound.blocks) +
                             " cubes; stacking " + std::to_string(po.blocks));
    }
    task::Cell cell(client, options.config, o, say());
    task::WorldModel model(o.board);
    const auto plan = task::make_plan(c, level, o.board, po);
    task::RunOptions ro;
    ro.time_budget = budget > 0 ? budget : contest::time_limit(c);
    ro.stop_requested = [this] { return stop_requested.load(); };
    log.add("contest", std::string(contest::to_string(c)) + " level " + std::to_string(level) +
                           ": time budget " + std::to_string(static_cast<int>(ro.time_budget)) +
                           " s");
    task::Sequencer seq(cell, model, *plan, ro, [this](const task::Event& e) {
      log.add("contest", e.text, json{{"t", e.time}, {"event", e.kind}});
    });
    const task::RunReport r = seq.run();
    // Recalibrations during the run stay.
    calibration.set(std::make_shared<const vision::Calibration>(cell.calibration()));
    json out = json::parse(task::to_json(c, level, r));
    out["ok"] = r.goal_met;
    if (!options.hil.empty()) {
      const Endpoint ep = parse_endpoint(options.hil, "--hil", false);
      HilClient hil(ep.host, ep.port);
      const task::ScoreReport score =
          task::score(c, level, hil.world(), r.elapsed, workspace::load_board(options.board));
      out["score"] = json::parse(task::to_json(score));
    }
    return out;
  }

  json click(const json& body) {
    const json grab = pixel_of(body, "grab");
    std::optional<cv::Point2d> drop;
    if (body.contains("drop") && !body["drop"].is_null()) {
      const json d = pixel_of(body, "drop");
      drop = cv::Point2d(d[0].get<double>(), d[1].get<double>());
    }
    torque_on_if_off(client);
    const auto cal = calibrated(false);
    task::Cell cell(client, options.config, cell_options(cal.get()), say());
    const task::ClickResult r = task::click_grab_drop(
        cell, cv::Point2d(grab[0].get<double>(), grab[1].get<double>()), drop);
    json out{{"ok", r.picked && (r.placed || !drop)},
             {"block", r.block},
             {"picked", r.picked},
             {"placed", r.placed},
             {"from_mm", {r.from.x() * 1e3, r.from.y() * 1e3, r.from.z() * 1e3}},
             {"opening_mm", r.opening * 1e3},
             {"why", r.why}};
    if (r.placed)
      out["to_mm"] = {r.to.surface.x() * 1e3, r.to.surface.y() * 1e3, r.to.surface.z() * 1e3};
    return out;
  }

  json repeat(int cycles, std::vector<TeachStep> recording) {
    if (recording.empty()) throw Error("teach-repeat: nothing taught (record waypoints first)");
    torque_on_if_off(client);
    int moves = 0;
    for (int k = 1; k <= cycles; ++k) {
      log.add("repeat", "cycle " + std::to_string(k) + " of " + std::to_string(cycles));
      for (std::size_t i = 0; i < recording.size(); ++i) {
        if (stop_requested)
          throw Error("teach-repeat: stopped by the operator in cycle " + std::to_string(k));
        const TeachStep& step = recording[i];
        if (step.kind == TeachStep::Kind::kWaypoint) {
          const json m = move_to(step.waypoint, 0, "waypoint " + std::to_string(i));
          if (!m.value("ok", true))
            throw Error("teach-repeat: cycle " + std::to_string(k) + ", waypoint " +
                        std::to_string(i) + ": " + m["state"].get<std::string>() + " (" +
                        m["reason"].get<std::string>() + ")");
          ++moves;
          continue;
        }
        if (step.kind == TeachStep::Kind::kOpen)
          client.gripper_open();
        else
          client.gripper_close();
        std::this_thread::sleep_for(kGripperTravel);
      }
    }
    return json{{"cycles", cycles}, {"moves", moves}};
  }

  json teach_steps() const {
    json out = json::array();
    for (const TeachStep& s : steps) {
      if (s.kind == TeachStep::Kind::kWaypoint)
        out.push_back(json{{"waypoint", s.waypoint}});
      else
        out.push_back(json{{"gripper", std::string(to_string(s.kind))}});
    }
    return out;
  }

  json immediate(const std::string& name, const json& body) {
    if (name == "torque") {
      if (!body.contains("on") || !body["on"].is_boolean())
        throw Error("torque: give {\"on\": true} or {\"on\": false}");
      client.set_torque(body["on"].get<bool>());
      return json{{"torque", body["on"]}};
    }
    if (name == "gripper") {
      const std::string a = text(body, "action");
      if (a == "open")
        client.gripper_open();
      else if (a == "close")
        client.gripper_close();
      else
        throw Error("gripper: action '" + a + "' is not open or close");
      return json{{"gripper", a}};
    }
    if (name == "clear-fault") {
      client.clear_fault();
      return json{{"lifecycle", pb::ControllerStatus::Lifecycle_Name(client.status().lifecycle())}};
    }
    if (name == "stop") {
      stop_requested = true;
      client.stop();
      return json{{"stopped", true}};
    }
    const std::lock_guard lock(mutex);
    if (name.rfind("teach-", 0) == 0 && name != "teach-steps" && name != "teach-save" &&
        !running.empty())
      throw Busy("busy: " + running + " is running; teach waits for it");
    if (name == "teach-start") {
      client.set_torque(false);
      steps.clear();
      log.add("teach", "teach: torque off; move the arm by hand and record waypoints");
      return json{{"steps", 0}};
    }
    if (name == "teach-waypoint") {
      TeachStep step{TeachStep::Kind::kWaypoint,
                     present_joints(client, options.config.arm_joint_count(), false)};
      steps.push_back(step);
      log.add("teach", "waypoint recorded", json{{"joints", step.waypoint}});
      return json{{"steps", steps.size()}, {"waypoint", step.waypoint}};
    }
    if (name == "teach-open" || name == "teach-close") {
      steps.push_back(
          {name == "teach-open" ? TeachStep::Kind::kOpen : TeachStep::Kind::kClose, {}});
      return json{{"steps", steps.size()}};
    }
    if (name == "teach-steps") return json{{"steps", teach_steps()}};
    if (name == "teach-save") {
      const std::string file = text(body, "name", std::string("taught"));
      const bool plain =
          !file.empty() && file.size() <= 64 && std::all_of(file.begin(), file.end(), [](char ch) {
            return std::isalnum(static_cast<unsigned char>(ch)) != 0 || ch == '_' || ch == '-';
          });
      if (!plain)
        throw Error("teach-save: name '" + file + "' must be 1 to 64 letters, digits, _ or -");
      if (steps.empty()) throw Error("teach-save: nothing recorded yet");
      const std::filesystem::path path = options.teach_dir / (file + ".yaml");
      save_teach(path.string(), options.config, steps);
      log.add("teach", "saved " + std::to_string(steps.size()) + " steps to " + path.string());
      return json{{"path", path.string()}, {"steps", steps.size()}};
    }
    if (name == "twin-back-drive" || name == "twin-contest") {
      if (options.hil.empty())
        throw Error(name + ": the station has no twin (start it with --hil)");
      const Endpoint ep = parse_endpoint(options.hil, "--hil", false);
      HilClient hil(ep.host, ep.port);
      if (name == "twin-contest") {
        const std::string c = text(body, "name");
        const int level = static_cast<int>(number(body, "level", 1, 3, 1.0));
        const auto seed = static_cast<std::uint64_t>(number(body, "seed", 0, 1e9, 1.0));
        const auto w = hil.load_contest_scene(c, level, seed);
        log.add("twin", "the twin's board set to " + c + " level " + std::to_string(level) +
                            " seed " + std::to_string(seed));
        return json{{"blocks", w.blocks_size()}};
      }
      const std::string joint = text(body, "joint");
      const JointConfig* j = options.config.joint(joint);
      if (j == nullptr) throw Error("twin-back-drive: '" + joint + "' is not a joint of the arm");
      const double q = number(body, "position", j->lower, j->upper);
      const double v = number(body, "velocity", 0.01, 10, 1.0);
      hil.back_drive(joint, q, v);
      return json{{"joint", joint}, {"position", q}};
    }
    throw Error("command '" + name + "' is not known");
  }

  json command(const std::string& name, const json& body) {
    const std::size_t n = options.config.arm_joint_count();
    if (name == "jog") {
      if (!body.contains("joints") || !body["joints"].is_array() || body["joints"].size() != n)
        throw Error("jog: give joints: " + std::to_string(n) + " angles [rad]");
      std::vector<double> goal;
      for (const auto& v : body["joints"]) {
        if (!v.is_number() || !std::isfinite(v.get<double>()))
          throw Error("jog: joints: " + v.dump() + " is not a finite number");
        goal.push_back(v.get<double>());
      }
      const double seconds = number(body, "seconds", 0, 60, 0.0);
      (void)planner.plan({goal, goal});  // the limits, named, before the job starts
      return start("jog", [this, goal, seconds] { return move_to(goal, seconds, "jog"); });
    }
    if (name == "home")
      return start("home", [this] { return move_to(options.config.home, 0, "home"); });
    if (name == "sleep")
      return start("sleep", [this] { return move_to(options.config.sleep, 0, "sleep"); });
    if (name == "reboot") {
      const auto id = static_cast<std::uint8_t>(number(body, "id", 1, 252));
      if (options.config.servo(id) == nullptr)
        throw Error("reboot: servo " + std::to_string(id) + " is not on the arm");
      return start("reboot", [this, id] {
        client.reboot_servo(id);
        return json{{"rebooted", id}};
      });
    }
    if (name == "teach-repeat") {
      const int cycles = static_cast<int>(number(body, "cycles", 1, 1000, 1.0));
      std::vector<TeachStep> recording;
      {
        const std::lock_guard lock(mutex);
        recording = steps;
      }
      return start("teach-repeat", [this, cycles, recording] { return repeat(cycles, recording); });
    }
    if (name == "calibrate")
      return start("calibrate", [this] {
        const auto c = calibrated(true);
        return json{{"reprojection_rms_px", c->reprojection_rms}, {"tags_used", c->tags_used}};
      });
    if (name == "click") {
      (void)pixel_of(body, "grab");
      return start("click", [this, body] { return click(body); });
    }
    if (name == "contest") {
      contest::check_level(contest::parse_contest(text(body, "name")),
                           static_cast<int>(number(body, "level", 1, 3, 1.0)));
      return start("contest", [this, body] { return contest(body); });
    }
    return immediate(name, body);
  }
};

Jobs::Jobs(const StationOptions& options, ControllerClient& commander, EventLog& log,
           CalibrationStore& calibration, Views& views)
    : impl_(std::make_unique<Impl>(options, commander, log, calibration, views)) {
  impl_->worker = std::thread([this] { impl_->work(); });
}

Jobs::~Jobs() {
  stop();
}

void Jobs::stop() {
  {
    const std::lock_guard lock(impl_->mutex);
    if (impl_->stopping) return;
    impl_->stopping = true;
    impl_->stop_requested = true;
  }
  impl_->wake.notify_all();
  if (impl_->worker.joinable()) impl_->worker.join();
}

json Jobs::command(const std::string& name, const json& body) {
  return impl_->command(name, body);
}

bool Jobs::handles(const std::string& name) const {
  return std::find(kJobs.begin(), kJobs.end(), name) != kJobs.end() ||
         std::find(kImmediate.begin(), kImmediate.end(), name) != kImmediate.end();
}

std::vector<std::string> Jobs::names() {
  std::vector<std::string> all = kJobs;
  all.insert(all.end(), kImmediate.begin(), kImmediate.end());
  return all;
}

json Jobs::status() const {
  const std::lock_guard lock(impl_->mutex);
  json out{{"running", !impl_->running.empty()}, {"name", impl_->running}, {"id", impl_->job_id}};
  if (!impl_->running.empty())
    out["seconds"] = std::chrono::duration<double>(Clock::now() - impl_->started).count();
  out["last"] = impl_->last;
  out["teach_steps"] = impl_->steps.size();
  return out;
}

void Jobs::interrupt() {
  impl_->stop_requested = true;
}

}  // namespace armlab::host::station
