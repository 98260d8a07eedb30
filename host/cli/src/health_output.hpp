// The controller's health as armlab-host prints it (state, clear-fault, reboot): the
// lifecycle with the fault's reason, and each servo's health line, as text or JSON fields.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "armlab/common/arm_config.hpp"
#include "armlab/host/clients/servo_health.hpp"
#include "controller.pb.h"

namespace armlab::host::cli {

// "ACTIVE", or "FAULT (servo 4 (elbow): no answer for 25 cycles)" with the reason given.
[[nodiscard]] std::string lifecycle_text(const armlab::controller::v1::ControllerStatus& s);

// {id, name, joint, responding, consecutive_misses, temperature_c, voltage_v (null: not read
// yet), hardware_error (the bits), hardware_errors (their names)}.
[[nodiscard]] nlohmann::json servo_json(const ServoHealthReport& r);
// Every servo of the state, in the order streamed.
[[nodiscard]] nlohmann::json servos_json(const ArmConfig& config,
                                         const armlab::controller::v1::JointState& s);
// Every servo's line (describe()), each indented by two spaces.
void print_servos(const ArmConfig& config, const armlab::controller::v1::JointState& s);

// Servo `id`'s health in the state; when the controller does not stream it, a report with
// the id and names only, not responding.
[[nodiscard]] ServoHealthReport health_of(const ArmConfig& config,
                                          const armlab::controller::v1::JointState& s,
                                          std::uint8_t id);

}  // namespace armlab::host::cli
