// One X-series servo's output stage as its firmware and motor make it: the position loop
// (PID on the position error, in the control table's units), PWM, and the DC motor's
// torque-speed line at the output shaft. Pure arithmetic: no MuJoCo, no control table; the
// emulated servo feeds it the registers and the physical horn state, and applies the torque
// it returns to the joint.
//
// Position loop (ROBOTIS e-manual, X-series "Position PID Gain" and its control block
// diagram): with the error e = Goal - Present in pulses (4096 a turn),
//   PWM = KPP e + KPI sum(e) + KPD de,  KPP = P / 128, KPI = I / 65536, KPD = D / 16,
// the sum and the difference taken once per firmware tick (kFirmwareTick: the e-manual gives
// the gains per tick, not the tick; 1 ms is ours), clamped to +-PWM Limit (885 = 100 %).
// Feedforward gains (registers 88, 90; 0 by default) are not modelled.
//
// Motor: at a PWM fraction u (PWM / 885, the share of the 12 V supply) and output speed w,
//   torque = stall_torque * (u - w / no_load_speed),
// the straight line of a DC motor in all four quadrants (backdriven faster than u allows, it
// brakes; at u = 0 the shorted H-bridge brakes with stall_torque / no_load_speed). Current is
// torque * stall_current / stall_torque (no-load current neglected); Present Load (XL430) is
// torque / stall_torque in 0.1 % (per mille), clamped to +-1000.
//
// Overload (e-manual, Hardware Error Status bit 5, "persistent load that exceeds maximum
// output"): the PID asking for at least PWM Limit without a break for the motor's
// overload_time trips it. A tripped drive, as Shutdown's default selects, gives no torque
// (the horn coasts) until reset(), which is what Reboot does.
#pragma once

#include <cstdint>

#include <string>

namespace armlab::hil {

// A servo's DC motor seen at its output shaft, at the rated 12 V (config/rx200.yaml's
// dynamics.motors; facts in RX200_DYNAMICS.md).
struct MotorModel {
  std::string model;         // e.g. "XM430-W350"
  double gear_ratio = 1;     // [-] (informational: the figures below are at the output)
  double stall_torque = 0;   // [N m]
  double stall_current = 0;  // [A]
  double no_load_speed = 0;  // [rad/s]
  double overload_time = 0;  // [s] saturated this long -> Overload Error
  // [A / (N m)] at the output: current per torque (stall_current / stall_torque).
  [[nodiscard]] double torque_constant_inverse() const noexcept {
    return stall_current / stall_torque;
  }
};

inline constexpr double kFirmwareTick = 0.001;  // [s] the position loop's period (assumed)
inline constexpr double kFullPwm = 885;         // [0.113 %] PWM that is 100 % of the supply

// Position P/I/D Gain register values (addresses 84, 82, 80).
struct PositionGains {
  std::uint16_t p = 800;
  std::uint16_t i = 0;
  std::uint16_t d = 0;
};

// Torque [N m] of `motor` at PWM fraction `u` (-1..1) and output speed [rad/s].
[[nodiscard]] double motor_torque(const MotorModel& motor, double u, double speed) noexcept;

class ServoDrive {
 public:
  ServoDrive(const MotorModel& motor, PositionGains gains, double pwm_limit = kFullPwm);

  // One step of dt [s] in position mode toward `goal` [rad] from the horn's angle [rad] and
  // velocity [rad/s] (all in the servo's own direction). Returns the output torque [N m].
  double step_position(double goal, double angle, double velocity, double dt) noexcept;
  // One step of dt in PWM mode at `goal_pwm` [0.113 %] (clamped to PWM Limit).
  double step_pwm(double goal_pwm, double velocity, double dt) noexcept;
  // Torque off: no output, the integrator and the overload timer cleared (the trip stays).
  void release() noexcept;
  // Reboot: clears the overload trip too.
  void reset() noexcept;

  void set_gains(PositionGains gains) noexcept { gains_ = gains; }
  void set_pwm_limit(double pwm_limit) noexcept { pwm_limit_ = pwm_limit; }

  [[nodiscard]] double pwm() const noexcept { return pwm_; }        // [0.113 %] Present PWM
  [[nodiscard]] double torque() const noexcept { return torque_; }  // [N m]
  [[nodiscard]] double current() const noexcept;                    // [A]
  [[nodiscard]] double load_permille() const noexcept;              // [0.1 %] Present Load
  [[nodiscard]] bool overloaded() const noexcept { return overloaded_; }
  [[nodiscard]] double saturated_for() const noexcept { return saturated_for_; }  // [s]
  [[nodiscard]] const MotorModel& motor() const noexcept { return motor_; }

 private:
  double output(double pwm, double velocity, double dt) noexcept;

  MotorModel motor_;
  PositionGains gains_;
  double pwm_limit_;
  double integral_ = 0;    // [pulse tick]
  double last_error_ = 0;  // [pulse]
  bool has_last_error_ = false;
  double pwm_ = 0;
  double torque_ = 0;
  double saturated_for_ = 0;  // [s]
  bool overloaded_ = false;
};

}  // namespace armlab::hil
