// The motion generator: the setpoint the arm should be at this cycle. It holds, follows the
// trajectory in force (sampled at the time since its start, which runs from the cycle whose
// setpoint it starts from), or stops (each joint braking to rest from the last setpoint at
// its acceleration limit). It watches the trajectory's path tolerance (against the goal
// sent last cycle, which the servos are tracking now) and its goal tolerance at the end,
// and the watchdog: a motion whose commander went quiet for watchdog_timeout, or left,
// stops. Each trajectory's life comes out as events (accepted, executing, then succeeded,
// aborted or preempted, with the reason and the numbers).
//
// Owns: the setpoint, the motion state, the executor running, the watchdog's last sign of
// the commander, the event ring. Inputs: commands (start, hold, stop, abort) between
// cycles; each cycle the measured joint positions and which joints were read fresh; the
// limited setpoint back from the SetpointLimiter (accept()). Output: the next setpoint
// (sample()), events, the published motion. Never touches the bus, never allocates: the
// executor is loaded and prepared outside the loop; a full event ring drops the oldest.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>

#include "armlab/common/arm_config.hpp"
#include "armlab/controller/control_types.hpp"
#include "armlab/controller/trajectory.hpp"

namespace armlab::controller {

class MotionGenerator {
 public:
  using Clock = std::chrono::steady_clock;
  using Fresh = std::array<bool, kMaxJoints>;  // joint j was read this cycle
  // Cycles an abort for a hardware error waits for the servo's error bits before it goes
  // out without them.
  static constexpr int kHardwareEventWait = 100;

  // Tolerances and the watchdog from `config.controller`; `limits` for holding and braking.
  MotionGenerator(const ArmConfig& config, const JointLimits& limits,
                  std::size_t arm_joints) noexcept
      : controller_(config.controller), limits_(limits), arm_joints_(arm_joints) {}

  // Commands (between cycles).
  // Starts `prepared` from the present setpoint; on rejection nothing changes.
  [[nodiscard]] Rejection start(TrajectoryExecutor& prepared, Clock::time_point now) noexcept;
  void hold() noexcept;                       // preempts the trajectory; holds the setpoint
  void stop(Clock::time_point now) noexcept;  // preempts it; brakes to rest
  // Ends the trajectory (aborted for `reason`) and holds the setpoint.
  void abort(TrajectoryEvent::Reason reason) noexcept;
  // Holds `measured` (within the position limits), at rest.
  void hold_at(const JointVector& measured) noexcept;
  // A servo raised its alert bit: the trajectory aborts (its event waits for the error bits,
  // see hardware_bits()) and a motion in progress brakes to rest.
  void hardware_error(std::uint8_t servo_id, Clock::time_point now) noexcept;
  // The error bits of `servo_id` were read: the abort waiting for them goes out.
  void hardware_bits(std::uint8_t servo_id, std::uint8_t bits) noexcept;
  // The commander's last message, and whether one holds the command lock (watchdog).
  void client_seen(Clock::time_point when, bool commander_present) noexcept {
    last_client_ = when;
    commander_present_ = commander_present;
  }

  // The cycle: the next setpoint at `now`, from the measured positions.
  [[nodiscard]] Setpoint sample(Clock::time_point now, const JointVector& measured,
                                const Fresh& fresh) noexcept;
  void accept(const Setpoint& limited) noexcept { setpoint_ = limited; }
  // The cycle at `now` is over (its setpoint belongs to that time).
  void end_cycle(Clock::time_point now) noexcept;

  [[nodiscard]] const Setpoint& setpoint() const noexcept { return setpoint_; }
  [[nodiscard]] Motion motion() const noexcept { return motion_; }
  [[nodiscard]] const TrajectoryExecutor* executor() const noexcept { return executor_; }
  [[nodiscard]] Clock::time_point last_cycle() const noexcept { return last_cycle_; }
  // The trajectory in progress (0: none) and its largest tracking error so far [rad].
  [[nodiscard]] std::uint64_t active_trajectory() const noexcept {
    return running_ ? executor_->trajectory().id : 0;
  }
  [[nodiscard]] double max_tracking_error() const noexcept { return max_tracking_error_; }
  [[nodiscard]] bool pop_event(TrajectoryEvent& out) noexcept { return events_.pop(out); }

 private:
  [[nodiscard]] TrajectoryEvent event(TrajectoryEvent::State state,
                                      TrajectoryEvent::Reason reason) const noexcept;
  void end(TrajectoryEvent::State state, TrajectoryEvent::Reason reason) noexcept;
  void begin_stop(Clock::time_point now, TrajectoryEvent::Reason reason) noexcept;
  void follow(Clock::time_point now, const JointVector& measured, const Fresh& fresh,
              Setpoint& next) noexcept;
  void finish_if_at_goal(double elapsed, const JointVector& measured) noexcept;
  void brake_step(Clock::time_point now, Setpoint& next) noexcept;

  const ControllerConfig& controller_;
  const JointLimits& limits_;
  std::size_t arm_joints_;

  Setpoint setpoint_{};
  Motion motion_ = Motion::kHold;
  TrajectoryExecutor* executor_ = nullptr;
  Clock::time_point trajectory_start_{};
  Clock::time_point last_cycle_{};  // time of the last cycle (its setpoint's time)
  bool running_ = false;            // a trajectory counts as in progress (for events)
  double max_tracking_error_ = 0;   // [rad]
  Setpoint stop_from_{};
  Clock::time_point stop_start_{};
  Clock::time_point last_client_{};
  bool commander_present_ = false;
  // A trajectory aborted by a hardware error: its event waits for the error bits.
  bool hw_event_pending_ = false;
  TrajectoryEvent hw_event_{};
  int hw_event_wait_ = 0;
  Ring<TrajectoryEvent, 64> events_;
};

}  // namespace armlab::controller
