#include "armlab/host/clients/servo_select.hpp"

#include <charconv>

#include "armlab/common/error.hpp"

namespace armlab::host {

namespace {

std::string valid_choices(const ArmConfig& config) {
  std::string joints, servos;
  for (const JointConfig& j : config.joints) joints += (joints.empty() ? "" : ", ") + j.name;
  for (const ServoConfig& s : config.servos)
    servos += (servos.empty() ? "" : ", ") + std::to_string(s.id) + " " + s.name;
  return "joints: " + joints + "; servos: " + servos;
}

}  // namespace

std::uint8_t select_servo(const ArmConfig& config, std::string_view text,
                          std::string_view command) {
  if (const JointConfig* j = config.joint(std::string(text)); j != nullptr && !j->servo_ids.empty())
    return j->servo_ids.front();
  for (const ServoConfig& s : config.servos) {
    if (s.name == text) return s.id;
  }
  unsigned id = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), id);
  const bool number = ec == std::errc() && end == text.data() + text.size() && !text.empty();
  if (number && id <= 0xFF && config.servo(static_cast<std::uint8_t>(id)) != nullptr)
    return static_cast<std::uint8_t>(id);
  const std::string what =
      number ? "servo ID " + std::string(text) + " is not on " + config.name + "'s bus"
             : "'" + std::string(text) + "' is neither a joint, a servo nor a servo ID of " +
                   config.name;
  throw Error(std::string(command) + ": " + what + " (" + valid_choices(config) + ")");
}

}  // namespace armlab::host
