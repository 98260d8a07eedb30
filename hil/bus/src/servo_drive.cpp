#include "armlab/hil/servo_drive.hpp"

#include <algorithm>
#include <cmath>

#include "armlab/common/arm_config.hpp"

namespace armlab::hil {

double motor_torque(const MotorModel& motor, double u, double speed) noexcept {
  return motor.stall_torque * (std::clamp(u, -1.0, 1.0) - speed / motor.no_load_speed);
}

ServoDrive::ServoDrive(const MotorModel& motor, PositionGains gains, double pwm_limit)
    : motor_(motor), gains_(gains), pwm_limit_(std::clamp(pwm_limit, 0.0, kFullPwm)) {}

double ServoDrive::step_position(double goal, double angle, double velocity, double dt) noexcept {
  const double error = (goal - angle) / kRadPerCount;  // [pulse]
  const double ticks = dt / kFirmwareTick;
  // The error's change per tick; on the first step after torque on there is no history.
  const double derivative = has_last_error_ ? (error - last_error_) / ticks : 0.0;
  last_error_ = error;
  has_last_error_ = true;
  const double kpp = gains_.p / 128.0, kpi = gains_.i / 65536.0, kpd = gains_.d / 16.0;
  const double demand = kpp * error + kpi * (integral_ + error * ticks) + kpd * derivative;
  // Anti-windup: the sum grows only while the output is not pinned at the limit.
  if (std::abs(demand) < pwm_limit_) integral_ += error * ticks;
  return output(demand, velocity, dt);
}

double ServoDrive::step_pwm(double goal_pwm, double velocity, double dt) noexcept {
  has_last_error_ = false;
  integral_ = 0;
  return output(goal_pwm, velocity, dt);
}

double ServoDrive::output(double demand, double velocity, double dt) noexcept {
  const bool saturated = std::abs(demand) >= pwm_limit_;
  saturated_for_ = saturated ? saturated_for_ + dt : 0.0;
  if (saturated_for_ >= motor_.overload_time) overloaded_ = true;
  if (overloaded_) {
    pwm_ = 0;
    torque_ = 0;
    return 0;
  }
  pwm_ = std::clamp(demand, -pwm_limit_, pwm_limit_);
  torque_ = motor_torque(motor_, pwm_ / kFullPwm, velocity);
  return torque_;
}

void ServoDrive::release() noexcept {
  integral_ = 0;
  has_last_error_ = false;
  pwm_ = 0;
  torque_ = 0;
  saturated_for_ = 0;
}

void ServoDrive::reset() noexcept {
  release();
  overloaded_ = false;
}

double ServoDrive::current() const noexcept {
  return torque_ * motor_.torque_constant_inverse();
}

double ServoDrive::load_permille() const noexcept {
  return std::clamp(1000.0 * torque_ / motor_.stall_torque, -1000.0, 1000.0);
}

}  // namespace armlab::hil
