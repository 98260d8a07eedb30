#include "armlab/controller/gripper_loop.hpp"

#include <algorithm>
#include <cmath>

namespace armlab::controller {

void GripperLoop::command(Mode mode, double effort, double target) noexcept {
  effort_ = effort > 0 ? std::min(effort, 1.0) : default_effort_;
  mode_ = mode;
  target_ = target;
}

std::int16_t GripperLoop::pwm(double measured) const noexcept {
  const double limit = effort_ * kFullPwm;
  double pwm = 0;
  switch (mode_) {
    case Mode::kIdle:
      pwm = 0;
      break;
    case Mode::kOpen:
      pwm = open_sign_ * limit;
      break;
    case Mode::kClose:
      pwm = -open_sign_ * limit;
      break;
    case Mode::kPosition: {
      const double err = target_ - measured;
      pwm = std::clamp(open_sign_ * kGain * err * kFullPwm, -limit, limit);
      break;
    }
  }
  return static_cast<std::int16_t>(std::lround(pwm));
}

}  // namespace armlab::controller
