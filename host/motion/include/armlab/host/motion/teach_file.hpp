// The teach-and-repeat recording (armlab-host teach / repeat): arm joint angles taught by
// hand and the gripper events between them, in order, as YAML:
//
//   # armlab teach recording: arm joint angles [rad] and gripper events, in order
//   joints: [waist, shoulder, elbow, wrist_angle, wrist_rotate]
//   steps:
//     - {waypoint: [0.4, -0.2, 0.6, 0.8, 0]}
//     - {gripper: close}
//
// format_teach and parse_teach are pure (text in, text out); save_teach and load_teach only
// add the file.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "armlab/common/arm_config.hpp"

namespace armlab::host {

struct TeachStep {
  enum class Kind { kWaypoint, kOpen, kClose };
  Kind kind = Kind::kWaypoint;
  std::vector<double> waypoint;  // [rad] one per arm joint, in the description's order; kWaypoint

  bool operator==(const TeachStep&) const = default;
};

// "waypoint", "open" or "close": the recording's words.
[[nodiscard]] std::string_view to_string(TeachStep::Kind kind) noexcept;

// The recording as YAML text, its joints named after the description's arm joints.
[[nodiscard]] std::string format_teach(const ArmConfig& config,
                                       const std::vector<TeachStep>& steps);

// Reads a recording from its text; `source` names it in errors. Refuses it with ConfigError
// naming the source, the line and the rule, e.g. "taught.yaml:5: steps[1]: elbow 1.9 rad is
// outside -2.1..1.6 rad". The rules: `joints` lists the description's arm joints in order;
// `steps` is a non-empty list of which each is a `waypoint` (one finite angle per arm joint,
// within that joint's limits) or a `gripper` event (open or close).
[[nodiscard]] std::vector<TeachStep> parse_teach(const std::string& text, const ArmConfig& config,
                                                 const std::string& source);

// Writes format_teach's text to `path`; throws IoError when it cannot.
void save_teach(const std::string& path, const ArmConfig& config,
                const std::vector<TeachStep>& steps);

// parse_teach of the file at `path`; throws IoError when it cannot be read.
[[nodiscard]] std::vector<TeachStep> load_teach(const std::string& path, const ArmConfig& config);

}  // namespace armlab::host
