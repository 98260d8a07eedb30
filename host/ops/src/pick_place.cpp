#include "armlab/host/ops/pick_place.hpp"

#include <spdlog/spdlog.h>

#include <sstream>

#include "armlab/common/kinematics.hpp"
#include "armlab/host/motion/pick_place.hpp"

namespace armlab::host::ops {

namespace {

PickPlacePlan plan_for(const PickPlacePlanner& planner, const kin::JointAngles& current,
                       const PickPlaceRequest& req) {
  if (req.pick) {
    PickTarget t;
    t.top_centre = req.at;
    t.yaw = req.yaw;
    t.size = req.size;
    return planner.pick(current, t);
  }
  PlaceTarget t;
  t.surface = req.at;
  t.yaw = req.yaw;
  return planner.place(current, t, req.size);
}

double deg(double rad) {
  return rad * 180.0 / kPi;
}

}  // namespace

PickPlaceResult pick_place(ControllerClient& c, const ArmConfig& config,
                           const PickPlaceRequest& req, const Hooks& hooks) {
  PickPlaceResult out;
  out.what = req.pick ? "pick" : "place";
  hooks.check(out.what);
  torque_on_if_off(c);
  const PickPlacePlanner planner(config);
  const kin::JointAngles current =
      kin::to_joint_angles(present_joints(c, config.arm_joint_count(), true));
  const PickPlacePlan plan = plan_for(planner, current, req);
  out.pitch = plan.pitch;
  out.motion_time = plan.motion_time;
  out.note = plan.note;
  spdlog::debug("{}: {} steps, {:.3f} s of motion at pitch {:.1f} deg", out.what, plan.steps.size(),
                plan.motion_time, deg(plan.pitch));
  if (!plan.note.empty()) hooks.say(plan.note);
  execute_plan(c, config, plan, [&](const StepReport& r) {
    PickPlaceStepResult s;
    s.label = r.step->label;
    s.state = r.state;
    s.gripper = r.step->kind != PlanStep::Kind::kMove;
    s.duration = s.gripper ? 0 : r.step->move.duration;
    s.opening = 2 * (config.finger_offset(r.gripper) - config.gripper.pad_thickness);
    out.steps.push_back(s);
    hooks.say(to_text(s));
    hooks.check(out.what);
  });
  return out;
}

std::string to_text(const PickPlaceStepResult& s) {
  std::ostringstream o;
  o.precision(3);
  o << s.label << " " << s.state;
  if (s.gripper)
    o << " (pads " << s.opening * 1e3 << " mm apart)";
  else
    o << " in " << s.duration << " s";
  return o.str();
}

nlohmann::json to_json(const PickPlaceResult& r) {
  nlohmann::json steps = nlohmann::json::array();
  for (const PickPlaceStepResult& s : r.steps) {
    nlohmann::json j{{"step", s.label}, {"state", s.state}};
    if (s.gripper)
      j["opening_mm"] = s.opening * 1e3;
    else
      j["duration_s"] = s.duration;
    steps.push_back(std::move(j));
  }
  return nlohmann::json{{r.what, "SUCCEEDED"},
                        {"ok", true},
                        {"pitch_deg", deg(r.pitch)},
                        {"note", r.note},
                        {"motion_time_s", r.motion_time},
                        {"steps", std::move(steps)}};
}

}  // namespace armlab::host::ops
