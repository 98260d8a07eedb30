// The setpoint limiter: the last guard between the motion and the servos. Whatever the
// motion asks for, the goal written is finite, inside each joint's position limits, and
// never steps further from the previous setpoint than the joint's velocity limit allows
// over the time since the last cycle (at most two periods, so a late cycle cannot be used
// to jump). A non-finite setpoint (which a validated trajectory cannot produce) is replaced
// by the previous one at rest, and the caller is told so it can end the motion.
//
// Owns: the arm's limits and the joints' count conversion; no state between cycles.
// Input: the previous setpoint, the next one, the time since the last cycle. Output: the
// next setpoint made safe, in place, and the Goal Position counts [0..4095] of each joint.
// Accelerations are not clamped here: trajectories are checked against the acceleration
// limits when validated and begun, and stops brake at them (MotionGenerator). Never touches
// the bus, never allocates.
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>

#include "armlab/common/arm_config.hpp"
#include "armlab/controller/trajectory.hpp"

namespace armlab::controller {

class SetpointLimiter {
 public:
  using Clock = std::chrono::steady_clock;
  using Goals = std::array<std::int32_t, kMaxJoints>;

  // `period` [s]: the loop's nominal period; `arm_joints`: joints limited (the gripper's is not).
  SetpointLimiter(const ArmConfig& config, const JointLimits& limits, std::size_t arm_joints,
                  double period) noexcept
      : config_(config), limits_(limits), arm_joints_(arm_joints), period_(period) {}

  // [s] the interval a step is limited over: since `last_cycle` (none yet: one period),
  // within [0, 2 periods].
  [[nodiscard]] double interval(Clock::time_point now,
                                Clock::time_point last_cycle) const noexcept {
    if (last_cycle == Clock::time_point{}) return period_;
    return std::clamp(std::chrono::duration<double>(now - last_cycle).count(), 0.0, 2 * period_);
  }
  // Makes `next` safe after `previous` over `interval` [s] and fills `goals`. Returns false
  // when `next` was not finite (it is then `previous` at rest, limited as well).
  [[nodiscard]] bool limit(const Setpoint& previous, Setpoint& next, double interval,
                           Goals& goals) const noexcept;
  // Goal Position counts of `joint` at `position` [rad], within the servo's range.
  [[nodiscard]] std::int32_t goal_counts(std::size_t joint, double position) const noexcept;

 private:
  const ArmConfig& config_;
  const JointLimits& limits_;
  std::size_t arm_joints_;
  double period_;  // [s]
};

}  // namespace armlab::controller
