// A servo's health as the controller streams it (JointState.servos), named from the arm
// description and put in words for people: which servo, whether it answers, its temperature
// and voltage, and its latched Hardware Error Status (70) bits by name ("overload").
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"

namespace armlab::controller::v1 {
class ServoHealth;
}  // namespace armlab::controller::v1

namespace armlab::host {

struct ServoHealthReport {
  std::uint8_t id = 0;
  std::string name;   // the servo's name in the arm description; empty if it has none
  std::string joint;  // the joint it drives; empty if none
  bool responding = false;
  std::uint32_t consecutive_misses = 0;  // reads missed in a row
  std::uint32_t temperature = 0;         // [deg C]; 0 = not read yet
  double voltage = 0;                    // [V]; 0 = not read yet
  std::uint8_t hardware_error = 0;       // Hardware Error Status bits
  std::vector<std::string> errors;       // those bits by name ("overload"), lowest bit first
};

// The names of the set Hardware Error Status bits, lowest first, as the Dynamixel decoder
// (dxl::describe_hardware_error) names them: "input voltage", "overheating", "motor
// encoder", "electrical shock", "overload", else "bit N". Empty for 0.
[[nodiscard]] std::vector<std::string> hardware_error_names(std::uint8_t bits);

// "servo 4 (elbow)", or "servo 9" for a servo the arm description does not have.
[[nodiscard]] std::string servo_label(const ArmConfig& config, std::uint8_t id);

// The streamed health of one servo, named from `config`. Bits above the register's 8 are
// kept as "bit N" names only.
[[nodiscard]] ServoHealthReport servo_health(const ArmConfig& config,
                                             const armlab::controller::v1::ServoHealth& h);

// One line: "servo 4 elbow  responding  45 C  12.1 V  hardware error: overload", or
// "... NOT RESPONDING (25 misses) ..."; a value not read yet shows as "-".
[[nodiscard]] std::string describe(const ServoHealthReport& r);

}  // namespace armlab::host
