// Which servo a person means on the command line: a joint name from the arm description
// ("elbow", "gripper": the servo that drives it), a servo's own name ("shoulder_shadow"), or
// a servo ID ("4"). Anything else is refused naming the value and listing the valid ones.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "armlab/common/arm_config.hpp"

namespace armlab::host {

// The servo ID `text` names in `config`; throws armlab::Error beginning with `command`:
// "reboot: 'knee' is neither a joint, a servo nor a servo ID of rx200 (joints: waist, ...;
// servos: 1 waist, 2 shoulder, 3 shoulder_shadow, ...)".
[[nodiscard]] std::uint8_t select_servo(const ArmConfig& config, std::string_view text,
                                        std::string_view command);

}  // namespace armlab::host
