#include "armlab/host/ops/teach.hpp"

#include <algorithm>
#include <cctype>

#include "armlab/common/error.hpp"
#include "armlab/host/clients/host_clock.hpp"

namespace armlab::host::ops {

void TeachRecorder::start() {
  client_.set_torque(false);
  steps_.clear();
  started_ = true;
}

void TeachRecorder::check_started(const char* what) const {
  if (!started_)
    throw Error(std::string("teach: cannot record ") + what +
                " before teaching has started: start teaching first (the torque goes off and "
                "the arm moves by hand), then record");
}

const TeachStep& TeachRecorder::waypoint() {
  check_started("a waypoint");
  steps_.push_back(
      {TeachStep::Kind::kWaypoint, present_joints(client_, config_.arm_joint_count())});
  return steps_.back();
}

void TeachRecorder::gripper(TeachStep::Kind kind) {
  if (kind == TeachStep::Kind::kWaypoint) throw Error("teach: a gripper event is open or close");
  check_started("a gripper event");
  steps_.push_back({kind, {}});
}

void TeachRecorder::save(const std::string& path) const {
  if (steps_.empty()) throw Error("teach: nothing recorded; " + path + " not written");
  save_teach(path, config_, steps_);
}

std::size_t TeachRecorder::waypoints() const noexcept {
  return static_cast<std::size_t>(
      std::count_if(steps_.begin(), steps_.end(),
                    [](const TeachStep& t) { return t.kind == TeachStep::Kind::kWaypoint; }));
}

nlohmann::json steps_json(const std::vector<TeachStep>& steps) {
  nlohmann::json out = nlohmann::json::array();
  for (const TeachStep& s : steps) {
    if (s.kind == TeachStep::Kind::kWaypoint)
      out.push_back(nlohmann::json{{"waypoint", s.waypoint}});
    else
      out.push_back(nlohmann::json{{"gripper", std::string(to_string(s.kind))}});
  }
  return out;
}

bool plain_name(const std::string& name) noexcept {
  return !name.empty() && name.size() <= 64 && std::all_of(name.begin(), name.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) != 0 || ch == '_' || ch == '-';
  });
}

namespace {

// One gripper event and the fingers' travel, on the host clock (the stop ends the wait).
void gripper_step(ControllerClient& c, TeachStep::Kind kind, const Hooks& hooks) {
  if (kind == TeachStep::Kind::kOpen)
    c.gripper_open();
  else
    c.gripper_close();
  hooks.say("gripper " + std::string(to_string(kind)));
  if (!clock::sleep_for(kGripperTravel, hooks.cancel)) hooks.check("repeat");
}

// One pass over the recording; false when a move did not succeed (r.reason says which).
bool one_cycle(ControllerClient& c, const ArmConfig& config, const std::vector<TeachStep>& steps,
               int k, RepeatResult& r, const Hooks& hooks) {
  for (std::size_t i = 0; i < steps.size(); ++i) {
    hooks.check("repeat: cycle " + std::to_string(k));
    const TeachStep& step = steps[i];
    if (step.kind != TeachStep::Kind::kWaypoint) {
      gripper_step(c, step.kind, hooks);
      ++r.gripper_events;
      continue;
    }
    r.moves.push_back(
        move_joints(c, config, step.waypoint, "waypoint " + std::to_string(i), 0, hooks));
    const MoveResult& m = r.moves.back();
    hooks.say(to_text(m));
    if (!m.succeeded) {
      r.reason = "cycle " + std::to_string(k) + ", waypoint " + std::to_string(i) + ": " + m.state +
                 (m.reason.empty() ? "" : " (" + m.reason + ")");
      return false;
    }
  }
  return true;
}

}  // namespace

RepeatResult repeat(ControllerClient& c, const ArmConfig& config,
                    const std::vector<TeachStep>& steps, int cycles, const Hooks& hooks) {
  if (steps.empty()) throw Error("repeat: nothing taught (record waypoints first)");
  const double start = clock::now();
  torque_on_if_off(c);
  RepeatResult r;
  r.cycles = cycles;
  r.succeeded = true;
  for (int k = 1; k <= cycles && r.succeeded; ++k) {
    hooks.say("cycle " + std::to_string(k) + " of " + std::to_string(cycles));
    r.succeeded = one_cycle(c, config, steps, k, r, hooks);
    if (r.succeeded) r.cycles_done = k;
  }
  r.elapsed = clock::now() - start;
  return r;
}

nlohmann::json to_json(const RepeatResult& r) {
  nlohmann::json moves = nlohmann::json::array();
  for (const MoveResult& m : r.moves) moves.push_back(to_json(m));
  return nlohmann::json{{"ok", r.succeeded},
                        {"cycles", r.cycles},
                        {"cycles_done", r.cycles_done},
                        {"moves", r.moves.size()},
                        {"gripper_events", r.gripper_events},
                        {"elapsed_s", r.elapsed},
                        {"reason", r.reason},
                        {"trajectory", std::move(moves)}};
}

}  // namespace armlab::host::ops
