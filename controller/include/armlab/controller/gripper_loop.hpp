// The gripper's loop: what its servo is driven with each cycle. The gripper servo runs in
// PWM mode (as in the vendor driver): open and close push at an effort until the fingers
// stall on the block or the stops; a position is held by a proportional loop on PWM whose
// output is capped at the same effort.
//
// Owns: the gripper's mode, effort and target. Input: the command (between cycles) and the
// gripper joint's measured position (each cycle). Output: Goal PWM [-885..885] and the
// commanded position the state reports. Never touches the bus, never allocates; a mode
// change takes effect at the next pwm().
#pragma once

#include <cstdint>

namespace armlab::controller {

class GripperLoop {
 public:
  enum class Mode : std::uint8_t { kIdle, kOpen, kClose, kPosition };

  static constexpr double kGain = 4.0;       // [1/rad] PWM share per radian of error
  static constexpr double kFullPwm = 885.0;  // Goal PWM at full effort

  // `open_pwm`: the arm description's gripper.open_pwm (its sign says which way opens);
  // `default_effort` [0..1]: the effort of a command that gives none.
  GripperLoop(double open_pwm, double default_effort) noexcept
      : open_sign_(open_pwm >= 0 ? 1.0 : -1.0), default_effort_(default_effort) {}

  // Open, close or go to `target` [rad] at `effort` [0..1] (<= 0: the default; above 1: 1).
  void command(Mode mode, double effort, double target) noexcept;
  // No drive (PWM 0); the target stays what it was.
  void idle() noexcept { mode_ = Mode::kIdle; }

  // This cycle's Goal PWM, given the gripper joint's measured position [rad].
  [[nodiscard]] std::int16_t pwm(double measured) const noexcept;
  [[nodiscard]] Mode mode() const noexcept { return mode_; }
  [[nodiscard]] double target() const noexcept { return target_; }  // [rad]
  [[nodiscard]] double effort() const noexcept { return effort_; }  // [0..1]

 private:
  double open_sign_;
  double default_effort_;
  Mode mode_ = Mode::kIdle;
  double effort_ = 0;
  double target_ = 0;  // [rad]
};

}  // namespace armlab::controller
