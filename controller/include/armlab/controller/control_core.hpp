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
#pragma once

#include <array>
#include <chrono>
#include <cstdint>

#include "armlab/common/arm_config.hpp"
#include "armlab/controller/bus_master.hpp"
#include "armlab/controller/trajectory.hpp"

namespace armlab::controller {

enum class Lifecycle : std::uint8_t { kUnconfigured, kTorqueOff, kActive, kFault };

// A fixed ring for one thread: when full, a push drops the oldest item.
template <typename T, std::size_t N>
class Ring {
 public:
  void push(const T& item) noexcept {
    items_[(head_ + count_) % N] = item;
    if (count_ < N) {
      ++count_;
    } else {
      head_ = (head_ + 1) % N;
    }
  }
  [[nodiscard]] bool pop(T& out) noexcept {
    if (count_ == 0) return false;
    out = items_[head_];
    head_ = (head_ + 1) % N;
    --count_;
    return true;
  }

 private:
  std::array<T, N> items_{};
  std::size_t head_ = 0;
  std::size_t count_ = 0;
};

enum class Motion : std::uint8_t { kHold, kTrajectory, kStopping };

// A command as the loop receives it (the socket thread has validated what it could).
struct Command {
  enum class Kind : std::uint8_t {
    kTrajectory,  // the trajectory itself travels separately (see ControlCore::command)
    kHold,
    kStop,
    kEmergencyStop,
    kTorqueOn,
    kTorqueOff,
    kGripperOpen,
    kGripperClose,
    kGripperPosition,
    kRebootServo,
    kClearFault,
  } kind = Kind::kHold;
  std::uint64_t sequence = 0;
  std::uint32_t session = 0;
  double effort = 0;    // [0..1] gripper
  double position = 0;  // [rad] gripper
  std::uint8_t servo_id = 0;
};

// What happened to a command, for the socket thread to answer with.
struct CommandResult {
  std::uint64_t sequence = 0;
  std::uint32_t session = 0;
  enum class Code : std::uint8_t { kOk, kInvalid, kNotAllowed, kBusError } code = Code::kOk;
  enum class Why : std::uint8_t {
    kNone,
    kTrajectoryRejected,  // `rejection` says why
    kNotActive,           // needs torque on
    kInFault,
    kTorqueOffNotStopped,  // torque off refused while moving
    kUnknownServo,
    kNoAnswer,
    kHardwareError,      // a servo has a latched hardware error (servo_id, hardware_bits)
    kRebootWhileMoving,  // a reboot is refused while a trajectory or a stop runs
    kRebootNoAnswer,     // the servo did not answer the reboot instruction
    kRebootNotBack,      // it did not answer again within the boot time
    kRestoreFailed,      // writing its settings back (`address`) failed
    kInterrupted,        // an emergency stop interrupted this command
  } why = Why::kNone;
  std::uint16_t address = 0;  // kRestoreFailed: the register
  Rejection rejection{};
  std::uint8_t servo_id = 0;
  std::uint8_t hardware_bits = 0;
  Lifecycle lifecycle = Lifecycle::kUnconfigured;
};

// A trajectory changed state.
struct TrajectoryEvent {
  std::uint64_t id = 0;
  enum class State : std::uint8_t {
    kAccepted,
    kExecuting,
    kSucceeded,
    kAborted,
    kPreempted
  } state{};
  enum class Reason : std::uint8_t {
    kNone,
    kPathTolerance,
    kGoalTolerance,
    kHardwareError,
    kReplaced,
    kStopped,
    kHeld,
    kWatchdog,
    kFault,
    kTorqueOff,
  } reason = Reason::kNone;
  std::size_t joint = 0;           // the joint that broke a tolerance
  std::uint8_t servo_id = 0;       // hardware error: the servo
  std::uint8_t hardware_bits = 0;  // and its Hardware Error Status
  double max_tracking_error = 0;   // [rad]
  double final_error = 0;          // [rad]
};

// The state the loop publishes each cycle.
struct StateSnapshot {
  std::int64_t stamp_ns = 0;  // monotonic time of the read
  double age = 0;             // [s] since the last complete read
  Lifecycle lifecycle = Lifecycle::kUnconfigured;
  Motion motion = Motion::kHold;
  std::size_t joints = 0;   // arm joints + gripper
  JointVector position{};   // [rad] measured
  JointVector velocity{};   // [rad/s]
  JointVector effort{};     // [-1..1]
  JointVector commanded{};  // [rad]
  std::size_t servos = 0;
  std::array<std::uint8_t, kMaxServos> servo_id{};
  std::array<std::uint8_t, kMaxServos> hardware_error{};
  std::array<bool, kMaxServos> responding{};
  std::array<std::uint32_t, kMaxServos> misses{};      // consecutive reads missed
  std::array<std::uint8_t, kMaxServos> temperature{};  // [deg C], 0 = not read yet
  std::array<std::uint16_t, kMaxServos> voltage{};     // [0.1 V], 0 = not read yet
  enum class FaultReason : std::uint8_t {
    kNone,
    kReadFailures,    // a servo of the state read missed read_failures_to_fault cycles
    kNoHealthAnswer,  // a servo outside it (a shadow) missed its health reads
    kHardwareError
  } fault = FaultReason::kNone;
  std::uint8_t fault_servo = 0;    // the servo that stopped answering (ID)
  std::uint32_t fault_misses = 0;  // its reads missed in a row when the fault came
  std::uint8_t rebooting = 0;      // the servo being rebooted (ID), 0 = none
  std::uint64_t active_trajectory = 0;
  double max_tracking_error = 0;  // [rad] of the active trajectory
};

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
  [[nodiscard]] bool busy() const noexcept { return procedure_.step != Step::kNone; }
  [[nodiscard]] bool pop_result(CommandResult& out) noexcept;
  // The executor of the trajectory running or last run (nullptr before the first).
  [[nodiscard]] const TrajectoryExecutor* executor() const noexcept { return executor_; }

  // The commanding client's last message (for the watchdog), and whether one holds the lock.
  void client_seen(Clock::time_point when, bool commander_present) noexcept {
    last_client_ = when;
    commander_present_ = commander_present;
  }

  [[nodiscard]] const StateSnapshot& state() const noexcept { return state_; }
  [[nodiscard]] bool pop_event(TrajectoryEvent& out) noexcept;
  [[nodiscard]] const BusMaster& bus() const noexcept { return bus_; }
  [[nodiscard]] double period() const noexcept { return dt_; }
  [[nodiscard]] const JointLimits& limits() const noexcept { return limits_; }
  [[nodiscard]] int consecutive_failures() const noexcept { return consecutive_failures_; }
  // Cycles whose extra exchange was wanted but had no room, and extra exchanges made.
  [[nodiscard]] std::uint64_t extra_deferred() const noexcept { return extra_deferred_; }
  [[nodiscard]] std::uint64_t extra_done() const noexcept { return extra_done_; }
  // Cycles whose state read gave way to an extra exchange that found no room otherwise.
  [[nodiscard]] std::uint64_t reads_given_way() const noexcept { return reads_given_way_; }

 private:
  // A command that needs the bus, one exchange per cycle.
  enum class Step : std::uint8_t {
    kNone,
    kTorque,          // Sync Write of Torque Enable (torque_target_)
    kReboot,          // the Reboot instruction
    kRebootWait,      // until the servo answers the state read again
    kRestoreProfile,  // Profile Acceleration and Velocity back to 0 (restore_index_ says which)
    kRestoreTorque,   // Torque Enable 1 on the rebooted servo, goals written first
  };
  struct Procedure {
    Step step = Step::kNone;
    CommandResult result{};
    std::size_t servo = 0;  // index of the servo a reboot is for
    bool torque_after = false;
    int restore_index = 0;
    int tries = 0;
    Clock::time_point until{};  // kRebootWait: give up then
  };
  // What the cycle's extra exchange will be.
  enum class Extra : std::uint8_t { kNone, kProcedure, kHardwareError, kHealth };
  // A command's refusal, when there is one.
  struct Refusal {
    Refusal() = default;
    Refusal(CommandResult::Code c, CommandResult::Why w) : refused(true), code(c), why(w) {}
    bool refused = false;
    CommandResult::Code code{};
    CommandResult::Why why{};
  };

  // The cycle's steps: read the bus, the occasional health read, the next setpoint from
  // the motion (update), and the limits enforced and goals written (write).
  [[nodiscard]] bool read_step(Clock::time_point now) noexcept;  // true: an extra took its place
  void read(Clock::time_point now, Clock::time_point deadline) noexcept;
  void count_misses(Clock::time_point now) noexcept;
  void watch_hardware_errors(Clock::time_point now) noexcept;
  void note_status(std::size_t servo, std::uint8_t error, Clock::time_point now) noexcept;
  // [s] since servo i last answered (its state read, or its health read outside it).
  [[nodiscard]] double silent_for(std::size_t i, Clock::time_point now) const noexcept;
  void enter_fault(StateSnapshot::FaultReason why, std::size_t servo) noexcept;
  [[nodiscard]] Setpoint update(Clock::time_point now) noexcept;
  void follow_trajectory(Clock::time_point now, Setpoint& next) noexcept;
  void finish_if_at_goal(double elapsed) noexcept;
  // Whether the goal write may give way to the extra exchange.
  enum class GoalWrite : std::uint8_t { kAlways, kUnlessUnchanged, kGiveWay };
  void write(Clock::time_point now, Setpoint& next, GoalWrite mode) noexcept;
  [[nodiscard]] std::int32_t goal_counts(std::size_t joint, double position) const noexcept;
  // The extra exchange: what is wanted, whether it fits, and doing it.
  [[nodiscard]] Extra wanted_extra() const noexcept;
  [[nodiscard]] bool fits(Extra e) const noexcept;
  void run_extra(Extra e, Clock::time_point now) noexcept;
  void run_procedure(Clock::time_point now) noexcept;
  void read_hardware_error() noexcept;
  void read_health(Clock::time_point now) noexcept;
  void finish_procedure(CommandResult::Code code, CommandResult::Why why) noexcept;
  [[nodiscard]] TrajectoryEvent event(TrajectoryEvent::State state,
                                      TrajectoryEvent::Reason reason) const noexcept;
  // Commands.
  [[nodiscard]] Refusal start_trajectory(TrajectoryExecutor& prepared, Clock::time_point now,
                                         CommandResult& r) noexcept;
  [[nodiscard]] Refusal emergency_stop(const CommandResult& r) noexcept;
  [[nodiscard]] Refusal torque_on(const CommandResult& r) noexcept;
  [[nodiscard]] Refusal torque_off(const CommandResult& r) noexcept;
  [[nodiscard]] Refusal reboot_servo(std::uint8_t id, const CommandResult& r) noexcept;
  [[nodiscard]] Refusal clear_fault() noexcept;
  void begin_stop(Clock::time_point now, TrajectoryEvent::Reason reason) noexcept;
  void end_trajectory(TrajectoryEvent::State state, TrajectoryEvent::Reason reason) noexcept;
  void push_event(const TrajectoryEvent& e) noexcept;
  void hold_here() noexcept;  // setpoint = measured, at rest
  [[nodiscard]] std::int16_t gripper_pwm() noexcept;
  [[nodiscard]] double seconds(Clock::time_point a, Clock::time_point b) const noexcept {
    return std::chrono::duration<double>(a - b).count();
  }

  const ArmConfig& config_;
  BusMaster& bus_;
  JointLimits limits_;
  double dt_;
  std::size_t arm_joints_;
  std::array<ServoReading, kMaxServos> readings_{};
  StateSnapshot state_{};
  std::array<int, kMaxServos> misses_{};  // consecutive reads each servo missed
  std::array<Clock::time_point, kMaxServos> last_fresh_{};
  int consecutive_failures_ = 0;  // the worst servo's misses
  std::uint64_t cycles_ = 0;
  std::uint64_t health_every_ = 1;  // cycles between health reads (ten a second)
  std::size_t health_next_ = 0;     // servo whose voltage and temperature are read next
  bool health_due_ = false;
  std::array<std::uint8_t, kMaxServos> known_hw_error_{};
  std::array<bool, kMaxServos> alert_{};  // alert bit seen, the error bits not read yet
  // A trajectory aborted by a hardware error: its event waits for the error bits.
  bool hw_event_pending_ = false;
  TrajectoryEvent hw_event_{};
  int hw_event_wait_ = 0;

  // This cycle's bus budget (steady clock): the exchanges must be over by bus_end_; the
  // goal write keeps the bus busy until busy_until_.
  Clock::time_point bus_end_{};
  Clock::time_point busy_until_{};
  std::uint64_t extra_deferred_ = 0;
  std::uint64_t extra_done_ = 0;
  Procedure procedure_{};
  bool torque_target_ = false;
  // Results of procedures (an interrupted one and the emergency stop's may both be due).
  Ring<CommandResult, 4> results_;
  // The goals last written, to skip an unchanged write when the extra exchange needs room.
  std::array<std::int32_t, kMaxJoints> last_goals_{};
  std::int16_t last_pwm_ = 0;
  bool goals_written_ = false;
  Clock::time_point extra_waiting_since_{};
  std::uint64_t reads_given_way_ = 0;

  // Commanded state and the motion producing it.
  Setpoint setpoint_{};
  Motion motion_ = Motion::kHold;
  TrajectoryExecutor* executor_ = nullptr;
  Clock::time_point trajectory_start_{};
  Clock::time_point last_cycle_{};   // time of the last cycle (its setpoint's time)
  bool trajectory_running_ = false;  // a trajectory counts as in progress (for events)
  double max_tracking_error_ = 0;
  Setpoint stop_from_{};
  Clock::time_point stop_start_{};
  bool stop_ends_trajectory_ = false;

  // Gripper: PWM mode; open/close at an effort, or a position held by a P loop on PWM.
  enum class GripperMode : std::uint8_t {
    kIdle,
    kOpen,
    kClose,
    kPosition
  } gripper_mode_ = GripperMode::kIdle;
  double gripper_effort_ = 0;
  double gripper_target_ = 0;

  bool torque_on_ = false;  // what the controller last told the servos
  Clock::time_point last_client_{};
  bool commander_present_ = false;

  Ring<TrajectoryEvent, 64> events_;
};

}  // namespace armlab::controller
