#include "armlab/host/clients/servo_health.hpp"

#include <cstdio>

#include "armlab/dxl/protocol.hpp"
#include "controller.pb.h"

namespace armlab::host {

std::vector<std::string> hardware_error_names(std::uint8_t bits) {
  std::vector<std::string> names;
  for (unsigned bit = 0; bit < 8; ++bit) {
    const auto mask = static_cast<std::uint8_t>(1U << bit);
    if ((bits & mask) != 0) names.push_back(dxl::describe_hardware_error(mask));
  }
  return names;
}

std::string servo_label(const ArmConfig& config, std::uint8_t id) {
  const ServoConfig* s = config.servo(id);
  return "servo " + std::to_string(id) + (s != nullptr ? " (" + s->name + ")" : std::string());
}

ServoHealthReport servo_health(const ArmConfig& config,
                               const armlab::controller::v1::ServoHealth& h) {
  ServoHealthReport r;
  r.id = static_cast<std::uint8_t>(h.id());
  if (const ServoConfig* s = h.id() <= 0xFF ? config.servo(r.id) : nullptr; s != nullptr) {
    r.name = s->name;
    r.joint = s->joint;
  }
  r.responding = h.responding();
  r.consecutive_misses = h.consecutive_misses();
  r.temperature = h.temperature();
  r.voltage = h.voltage();
  r.hardware_error = static_cast<std::uint8_t>(h.hardware_error() & 0xFF);
  r.errors = hardware_error_names(r.hardware_error);
  for (unsigned bit = 8; bit < 32; ++bit) {
    if ((h.hardware_error() >> bit & 1U) != 0) r.errors.push_back("bit " + std::to_string(bit));
  }
  return r;
}

std::string describe(const ServoHealthReport& r) {
  char head[96];
  std::snprintf(head, sizeof head, "servo %u %-16s", static_cast<unsigned>(r.id),
                r.name.empty() ? "(not in the arm description)" : r.name.c_str());
  std::string out = head;
  const std::string answer =
      r.responding ? "responding"
                   : "NOT RESPONDING (" + std::to_string(r.consecutive_misses) + " misses)";
  char status[64];
  std::snprintf(status, sizeof status, "  %-27s", answer.c_str());
  out += status;
  char values[48];
  const std::string t = r.temperature == 0 ? "-" : std::to_string(r.temperature);
  if (r.voltage > 0)
    std::snprintf(values, sizeof values, "  %3s C  %4.1f V", t.c_str(), r.voltage);
  else
    std::snprintf(values, sizeof values, "  %3s C     - V", t.c_str());
  out += values;
  if (r.errors.empty()) return out + "  no hardware error";
  out += "  hardware error: ";
  for (std::size_t i = 0; i < r.errors.size(); ++i) out += (i > 0 ? ", " : "") + r.errors[i];
  return out;
}

}  // namespace armlab::host
