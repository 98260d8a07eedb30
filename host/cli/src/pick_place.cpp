// Pick and place of a cube through straight-line approaches: pick, place.
#include "armlab/host/motion/pick_place.hpp"

#include <spdlog/spdlog.h>

#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "arm_session.hpp"
#include "registry.hpp"

namespace armlab::host::cli {

namespace {

using json = nlohmann::json;

struct PickPlaceArgs {
  std::vector<double> at;  // [mm] pick: the top-face centre; place: the bottom face's
  double yaw = 0;          // [deg]
  double size = 25;        // [mm]
};

PickPlacePlan plan_for(const PickPlacePlanner& planner, const kin::JointAngles& current, bool pick,
                       const PickPlaceArgs& a) {
  const double yaw = a.yaw * kPi / 180.0;
  const double size = a.size * 1e-3;
  if (pick) {
    PickTarget t;
    t.top_centre = Eigen::Vector3d(a.at[0], a.at[1], a.at[2]) * 1e-3;
    t.yaw = yaw;
    t.size = size;
    return planner.pick(current, t);
  }
  PlaceTarget t;
  t.surface = Eigen::Vector3d(a.at[0], a.at[1], a.at[2]) * 1e-3;
  t.yaw = yaw;
  return planner.place(current, t, size);
}

int run_pick_place(const GlobalOptions& g, bool pick, const PickPlaceArgs& a) {
  ArmSession s(g);
  const ArmConfig& config = s.config;
  torque_on_if_off(s.client);
  const PickPlacePlanner planner(config);
  const kin::JointAngles current =
      kin::to_joint_angles(present_joints(s.client, config.arm_joint_count(), true));
  const PickPlacePlan plan = plan_for(planner, current, pick, a);
  const char* what = pick ? "pick" : "place";
  spdlog::debug("{}: {} steps, {:.3f} s of motion at pitch {:.1f} deg", what, plan.steps.size(),
                plan.motion_time, deg(plan.pitch));
  if (!plan.note.empty() && !g.json) std::cout << what << ": " << plan.note << "\n";
  json steps = json::array();
  execute_plan(s.client, config, plan, [&](const StepReport& r) {
    const double opening = 2 * (config.finger_offset(r.gripper) - config.gripper.pad_thickness);
    const bool gripper_step = r.step->kind != PlanStep::Kind::kMove;
    if (g.json) {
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
  if (g.json) {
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

}  // namespace

void register_pick_place_commands(Registry& r) {
  const GlobalOptions& g = r.globals();
  auto pick_args = std::make_shared<PickPlaceArgs>();
  auto* pick =
      r.add("pick", "Pick a cube: open, approach above, descend, close, lift (straight lines)",
            [pick_args, &g] { return run_pick_place(g, true, *pick_args); });
  pick->add_option("top", pick_args->at, "X Y Z: the block's top-face centre, world frame [mm]")
      ->required()
      ->expected(3);
  auto place_args = std::make_shared<PickPlaceArgs>();
  auto* place =
      r.add("place", "Place the held cube: approach above, descend, open, retreat (straight lines)",
            [place_args, &g] { return run_pick_place(g, false, *place_args); });
  place
      ->add_option("surface", place_args->at,
                   "X Y Z: where the block's bottom-face centre goes, world frame [mm] "
                   "(Z: the board 0, or the top of a stack)")
      ->required()
      ->expected(3);
  for (const auto& [sub, a] : {std::pair{pick, pick_args}, std::pair{place, place_args}}) {
    sub->add_option("--yaw", a->yaw, "The block's yaw, world frame [deg]")->capture_default_str();
    sub->add_option("--size", a->size, "Cube edge [mm]")
        ->check(CLI::Range(10.0, 60.0))
        ->capture_default_str();
    r.finite(sub).values({"X", "Y", "Z"}, a->at).value("--yaw", a->yaw).value("--size", a->size);
  }
}

}  // namespace armlab::host::cli
