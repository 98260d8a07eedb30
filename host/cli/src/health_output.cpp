#include "health_output.hpp"

#include <iostream>

namespace armlab::host::cli {

namespace pb = armlab::controller::v1;
using json = nlohmann::json;

std::string lifecycle_text(const pb::ControllerStatus& s) {
  std::string out = pb::ControllerStatus::Lifecycle_Name(s.lifecycle());
  if (!s.fault_reason().empty()) out += " (" + s.fault_reason() + ")";
  if (s.estop_latched())
    out += ", emergency stop LATCHED (" + s.estop_reason() + "; armlab-host reset-estop clears it)";
  return out;
}

json servo_json(const ServoHealthReport& r) {
  return {{"id", r.id},
          {"name", r.name},
          {"joint", r.joint},
          {"responding", r.responding},
          {"consecutive_misses", r.consecutive_misses},
          {"temperature_c", r.temperature == 0 ? json() : json(r.temperature)},
          {"voltage_v", r.voltage > 0 ? json(r.voltage) : json()},
          {"hardware_error", r.hardware_error},
          {"hardware_errors", r.errors}};
}

json servos_json(const ArmConfig& config, const pb::JointState& s) {
  json out = json::array();
  for (const pb::ServoHealth& h : s.servos()) out.push_back(servo_json(servo_health(config, h)));
  return out;
}

void print_servos(const ArmConfig& config, const pb::JointState& s) {
  for (const pb::ServoHealth& h : s.servos())
    std::cout << "  " << describe(servo_health(config, h)) << "\n";
}

ServoHealthReport health_of(const ArmConfig& config, const pb::JointState& s, std::uint8_t id) {
  for (const pb::ServoHealth& h : s.servos()) {
    if (h.id() == id) return servo_health(config, h);
  }
  pb::ServoHealth none;
  none.set_id(id);
  return servo_health(config, none);
}

}  // namespace armlab::host::cli
