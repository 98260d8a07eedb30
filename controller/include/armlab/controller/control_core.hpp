// The controller's cycle: read the servos, run the command in force, enforce limits, write
// goals. Pure logic over a BusMaster, driven by the loop thread (or a test) one cycle at a
// time; it never allocates, logs, throws or blocks beyond the bus's bounded waits.
//
// Lifecycle:
//   kUnconfigured -> (configure) -> kTorqueOff: servos read, torque off; the arm can be
//     moved by hand (teach mode); only torque-on, gripper-free reads and reboots are allowed.
//   kTorqueOff -> (torque on) -> kActive: holding the present position, executing
//     trajectories, stops and gripper commands.
//   kActive -> (torque off) -> kTorqueOff.
//   any -> kFault: the bus stopped answering (read_failures_to_fault cycles in a row).
//     Goals freeze at the last command; trajectories are refused until Clear Fault succeeds
//     (the bus reads again), which returns to kActive holding where the arm is, or to
//     kTorqueOff if torque is off.
// A servo hardware error (alert bit) aborts motion and holds every other joint; the servo
// and its named error bits are reported.
//
// The cycle's bus time is bounded: one state read, one goal write, and at most one more
// exchange (a step of a command in progress, a Hardware Error Status read, or a health
// read) only when what is left of the period holds it. Every exchange has a deadline inside
// the period. Commands that need the bus (torque on/off, reboot) are procedures over
// cycles: command() starts them and their result comes out of pop_result() when done.
//
// The core owns the bus, the readings, the lifecycle and the published state, and wires
// its parts, each with its own header and contract, in the order of a cycle:
//   read     the state read (BusBudget says whether an overdue extra takes its place)
//   check    ServoWatch: misses, staleness, alerts -> fault; BusProcedures: a rebooted
//            servo answering again
//   sample   MotionGenerator: hold, the trajectory, a stop; tolerances and the watchdog
//   limit    SetpointLimiter: finite, within position limits and the velocity step
//   write    the goals and GripperLoop's PWM (BusBudget: whether they give way), then the
//            one extra exchange where the period has room for it
//   publish  the StateSnapshot
// Commands pass the CommandGate first.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>

#include "armlab/common/arm_config.hpp"
#include "armlab/controller/bus_budget.hpp"
#include "armlab/controller/bus_master.hpp"
#include "armlab/controller/bus_procedure.hpp"
#include "armlab/controller/command_gate.hpp"
#include "armlab/controller/control_types.hpp"
#include "armlab/controller/gripper_loop.hpp"
#include "armlab/controller/motion_generator.hpp"
#include "armlab/controller/servo_watch.hpp"
#include "armlab/controller/setpoint_limiter.hpp"
#include "armlab/controller/trajectory.hpp"

namespace armlab::controller {

class ControlCore {
 public:
  using Clock = std::chrono::steady_clock;

  ControlCore(const ArmConfig& config, BusMaster& bus);

  // Outside the loop: bus configuration, first read. Throws Error.
  void configure();

  // One control cycle at time `now` (the trajectory clock; dt = the nominal period), its
  // bus exchanges over by `bus_deadline` on the steady clock (the loop's next wake-up).
  // Events land in the ring the caller drains with pop_event().
  void cycle(Clock::time_point now, Clock::time_point bus_deadline) noexcept;
  void cycle(Clock::time_point now) noexcept {
    cycle(now, Clock::now() +
                   std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(dt_)));
  }

  // Applies a command (between cycles). For kTrajectory, `prepared` is an executor loaded
  // and prepared outside the loop (validate_waypoints passed); when accepted it becomes the
  // running one (executor()) and the previous one is free again. Returns true with `out`
  // when the command is done; false when it goes on over the next cycles (torque, reboot):
  // its result then comes from pop_result(), and only an emergency stop may be given
  // before that.
  [[nodiscard]] bool command(const Command& c, TrajectoryExecutor* prepared, Clock::time_point now,
                             CommandResult& out) noexcept;
  [[nodiscard]] bool busy() const noexcept { return procedures_.busy(); }
  [[nodiscard]] bool pop_result(CommandResult& out) noexcept { return procedures_.pop_result(out); }
  // The executor of the trajectory running or last run (nullptr before the first).
  [[nodiscard]] const TrajectoryExecutor* executor() const noexcept { return motion_.executor(); }

  // The commanding client's last message (for the watchdog), and whether one holds the lock.
  void client_seen(Clock::time_point when, bool commander_present) noexcept {
    motion_.client_seen(when, commander_present);
  }

  [[nodiscard]] const StateSnapshot& state() const noexcept { return state_; }
  [[nodiscard]] bool pop_event(TrajectoryEvent& out) noexcept { return motion_.pop_event(out); }
  [[nodiscard]] const BusMaster& bus() const noexcept { return bus_; }
  [[nodiscard]] double period() const noexcept { return dt_; }
  [[nodiscard]] const JointLimits& limits() const noexcept { return limits_; }
  [[nodiscard]] int consecutive_failures() const noexcept { return watch_.consecutive_failures(); }
  // Cycles whose extra exchange was wanted but had no room, and extra exchanges made.
  [[nodiscard]] std::uint64_t extra_deferred() const noexcept { return budget_.extra_deferred(); }
  [[nodiscard]] std::uint64_t extra_done() const noexcept { return budget_.extra_done(); }
  // Cycles whose state read gave way to an extra exchange that found no room otherwise.
  [[nodiscard]] std::uint64_t reads_given_way() const noexcept { return budget_.reads_given_way(); }

 private:
  // The cycle's steps, in order.
  [[nodiscard]] bool read_or_give_way(Clock::time_point now) noexcept;  // true: gave way
  void read(Clock::time_point now, Clock::time_point deadline) noexcept;
  void check(Clock::time_point now) noexcept;
  [[nodiscard]] Setpoint sample(Clock::time_point now) noexcept;
  void write(Clock::time_point now, Setpoint& next, GoalWrite mode) noexcept;
  void extra_if_room(Extra extra, Clock::time_point now) noexcept;
  void publish() noexcept;
  // The extra exchange.
  [[nodiscard]] Extra wanted_extra() const noexcept;
  void run_extra(Extra e, Clock::time_point now) noexcept;
  void run_procedure(Clock::time_point now) noexcept;
  [[nodiscard]] bool exchange(const BusProcedures::Exchange& x) noexcept;
  void read_hardware_error() noexcept;
  void read_health(Clock::time_point now) noexcept;
  void enter_fault(StateSnapshot::FaultReason why, std::size_t servo) noexcept;
  [[nodiscard]] bool driving() const noexcept {
    return state_.lifecycle == Lifecycle::kActive || procedures_.torque_coming();
  }
  // Commands, once the gate let them through; true when refused after all.
  [[nodiscard]] CommandGate::View gate_view(bool trajectory_given,
                                            std::size_t servo) const noexcept;
  [[nodiscard]] bool apply(const Command& c, TrajectoryExecutor* prepared, std::size_t servo,
                           Clock::time_point now, CommandResult& r) noexcept;
  void emergency_stop(const CommandResult& r) noexcept;
  void torque_on(const CommandResult& r) noexcept;
  void clear_fault() noexcept;
  [[nodiscard]] std::size_t servo_index(std::uint8_t id) const noexcept;

  const ArmConfig& config_;
  BusMaster& bus_;
  JointLimits limits_;
  double dt_;
  std::size_t arm_joints_;
  std::array<ServoReading, kMaxServos> readings_{};
  StateSnapshot state_{};
  // The parts.
  BusBudget budget_;
  ServoWatch watch_;
  BusProcedures procedures_;
  MotionGenerator motion_;
  SetpointLimiter limiter_;
  GripperLoop gripper_;
  // The goals last written, to skip an unchanged write when the extra exchange needs room.
  SetpointLimiter::Goals last_goals_{};
  std::int16_t last_pwm_ = 0;
  bool goals_written_ = false;
};

}  // namespace armlab::controller
