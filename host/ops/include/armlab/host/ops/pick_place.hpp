// Pick and place of a cube through straight-line approaches (motion/pick_place.hpp): the
// plan from the setpoint the controller holds, then its steps one by one, each reported
// through Hooks as it finishes. A move that does not succeed throws MoveAborted naming the
// step; the operator's stop throws Cancelled before the next step.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/host/clients/controller_client.hpp"
#include "armlab/host/ops/hooks.hpp"

namespace armlab::host::ops {

struct PickPlaceRequest {
  bool pick = true;                              // false: place the held cube
  Eigen::Vector3d at = Eigen::Vector3d::Zero();  // [m] world: pick, the top-face centre;
                                                 // place, where the bottom face's centre goes
  double yaw = 0;                                // [rad] the block's, world frame
  double size = 0.025;                           // [m] cube edge
};

struct PickPlaceStepResult {
  std::string label;  // "approach", "descend", "close", ...
  std::string state;  // SUCCEEDED, or a gripper step's "done"
  bool gripper = false;
  double duration = 0;  // [s] a move's
  double opening = 0;   // [m] the pads apart after a gripper step
};

struct PickPlaceResult {
  std::string what;        // "pick" or "place"
  double pitch = 0;        // [rad] the grasp's (pi/2: straight down)
  double motion_time = 0;  // [s]
  std::string note;        // the planner's (e.g. the pitch was adjusted); often empty
  std::vector<PickPlaceStepResult> steps;
};

PickPlaceResult pick_place(ControllerClient& c, const ArmConfig& config,
                           const PickPlaceRequest& req, const Hooks& hooks = {});

// "approach SUCCEEDED in 0.8 s", "close done (pads 24.6 mm apart)"
[[nodiscard]] std::string to_text(const PickPlaceStepResult& s);
// {pick|place: SUCCEEDED, ok, pitch_deg, note, motion_time_s, steps: [{step, state,
//  duration_s | opening_mm}]}
[[nodiscard]] nlohmann::json to_json(const PickPlaceResult& r);

}  // namespace armlab::host::ops
