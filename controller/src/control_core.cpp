#include "armlab/controller/control_core.hpp"

#include <algorithm>
#include <cmath>
#include <thread>

#include "armlab/common/error.hpp"
#include "armlab/dxl/control_table.hpp"

namespace armlab::controller {

namespace {
// XM430-W350 stall current at 12 V in Present Current units (2.69 mA); XL430 reports load
// in 0.1 % of its maximum.
constexpr double kXmStallCurrentUnits = 2300.0 / 2.69;
constexpr double kXlFullLoadUnits = 1000.0;
constexpr double kGripperGain = 4.0;  // [1/rad] PWM share per radian of gripper error
constexpr double kFullPwm = 885.0;
// What the adapter and the operating system add to an exchange's wire time before its reply
// is in hand (a U2D2 in low-latency mode, or a pty): an extra exchange is begun only when
// this much is left after its wire time.
constexpr auto kTurnaround = std::chrono::microseconds(150);
// The bus work of a cycle ends this share of the period before the next one begins.
constexpr double kPeriodMargin = 0.05;
constexpr auto kRebootTime = std::chrono::seconds(3);  // [s] for a servo to answer again
constexpr int kProcedureTries = 5;                     // cycles a failing step is tried
constexpr int kHardwareEventWait = 100;                // cycles an abort waits for the error bits
constexpr double kMaxExtraWait = 0.05;  // [s] an extra exchange waits for room at most
}  // namespace

ControlCore::ControlCore(const ArmConfig& config, BusMaster& bus)
    : config_(config),
      bus_(bus),
      limits_(JointLimits::from(config)),
      dt_(1.0 / config.controller.rate),
      arm_joints_(std::min(config.arm_joint_count(), kMaxJoints - 1)) {
  const std::string too_fast = rate_limit_error(config, config.controller.rate, "controller.rate");
  if (!too_fast.empty()) throw ConfigError(too_fast);
  health_every_ = static_cast<std::uint64_t>(std::max(1.0, config.controller.rate / 10.0));
  state_.joints = config.joints.size();
  state_.servos = config.servos.size();
  for (std::size_t i = 0; i < state_.servos; ++i) state_.servo_id[i] = config.servos[i].id;
}

void ControlCore::configure() {
  bus_.configure();
  // A first complete read, so that torque on holds where the arm really is.
  for (int attempt = 0; attempt < 50; ++attempt) {
    read(Clock::now(), Clock::now() + std::chrono::milliseconds(50));
    count_misses(Clock::now());
    if (consecutive_failures_ == 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (consecutive_failures_ != 0)
    throw Error("the servos answered pings but not the first state read");
  // The servos outside the state read: a first health read each.
  for (std::size_t i = 0; i < state_.servos; ++i) {
    if (bus_.read_each_cycle(i)) continue;
    bus_end_ = Clock::now() + std::chrono::milliseconds(50);
    health_next_ = i;
    read_health(Clock::now());
  }
  health_next_ = 0;
  hold_here();
  state_.lifecycle = Lifecycle::kTorqueOff;
}

void ControlCore::hold_here() noexcept {
  for (std::size_t j = 0; j < arm_joints_; ++j) {
    setpoint_.position[j] = std::clamp(state_.position[j], limits_.lower[j], limits_.upper[j]);
    setpoint_.velocity[j] = 0;
    setpoint_.acceleration[j] = 0;
  }
  motion_ = Motion::kHold;
}

void ControlCore::push_event(const TrajectoryEvent& e) noexcept {
  events_.push(e);  // full: the oldest goes
}

bool ControlCore::pop_event(TrajectoryEvent& out) noexcept {
  return events_.pop(out);
}

TrajectoryEvent ControlCore::event(TrajectoryEvent::State state,
                                   TrajectoryEvent::Reason reason) const noexcept {
  TrajectoryEvent e;
  e.id = executor_ != nullptr ? executor_->trajectory().id : 0;
  e.state = state;
  e.reason = reason;
  e.max_tracking_error = max_tracking_error_;
  return e;
}

void ControlCore::end_trajectory(TrajectoryEvent::State st,
                                 TrajectoryEvent::Reason reason) noexcept {
  if (!trajectory_running_) return;
  push_event(event(st, reason));
  trajectory_running_ = false;
}

void ControlCore::begin_stop(Clock::time_point now, TrajectoryEvent::Reason reason) noexcept {
  if (trajectory_running_) end_trajectory(TrajectoryEvent::State::kAborted, reason);
  stop_from_ = setpoint_;
  // Braking starts from the last cycle's setpoint, at that cycle's time.
  stop_start_ = last_cycle_ == Clock::time_point{} ? now : std::min(now, last_cycle_);
  motion_ = Motion::kStopping;
}

// --- the cycle -------------------------------------------------------------------------

void ControlCore::cycle(Clock::time_point now, Clock::time_point bus_deadline) noexcept {
  bus_end_ = bus_deadline - std::chrono::duration_cast<Clock::duration>(
                                std::chrono::duration<double>(kPeriodMargin * dt_));
  const auto& wire = bus_.wire_times();
  // 1. Read (or, now and then, the extra exchange in its place).
  const bool read_gave_way = read_step(now);
  if (procedure_.step == Step::kRebootWait && bus_.read_each_cycle(procedure_.servo)) {
    if (readings_[procedure_.servo].fresh) {
      procedure_.step = Step::kRestoreProfile;
      procedure_.restore_index = 0;
      procedure_.tries = 0;
    } else if (now > procedure_.until) {
      finish_procedure(CommandResult::Code::kBusError, CommandResult::Why::kRebootNotBack);
    }
  }
  if (++cycles_ % health_every_ == 0 && state_.lifecycle != Lifecycle::kFault) health_due_ = true;

  // 2. Update: the next setpoint.
  if (state_.lifecycle == Lifecycle::kTorqueOff) {
    // The arm is free: the setpoint follows it so that torque on holds it there.
    hold_here();
  }
  const bool torque_coming = procedure_.step == Step::kTorque && torque_target_;
  const bool driving = state_.lifecycle == Lifecycle::kActive || torque_coming;

  // 3. Write, then at most one extra exchange where the period has room for it. When both
  // do not fit, an unchanged goal write gives way to the extra exchange, and so does a
  // changed one once the extra has waited kMaxExtraWait (the servos then hold the previous
  // goal for one cycle).
  const Extra extra = read_gave_way ? Extra::kNone : wanted_extra();  // one a cycle
  busy_until_ = Clock::now();
  if (driving) {
    Setpoint next = state_.lifecycle == Lifecycle::kActive ? update(now) : setpoint_;
    busy_until_ += wire.goal_write;
    const bool make_room = extra != Extra::kNone && !fits(extra);
    busy_until_ -= wire.goal_write;
    // Torque goes on only over goals written: those writes never give way.
    const bool overdue = seconds(now, extra_waiting_since_) > kMaxExtraWait && !torque_coming &&
                         procedure_.step != Step::kRestoreTorque;
    write(now, next,
          !make_room ? GoalWrite::kAlways
                     : (overdue ? GoalWrite::kGiveWay : GoalWrite::kUnlessUnchanged));
  }
  if (extra == Extra::kNone) {
    extra_waiting_since_ = now;
  } else if (fits(extra)) {
    run_extra(extra, now);
    extra_waiting_since_ = now;
  } else {
    ++extra_deferred_;
  }
  if (hw_event_pending_ && ++hw_event_wait_ > kHardwareEventWait) {
    push_event(hw_event_);  // the error bits could not be read: the abort goes without them
    hw_event_pending_ = false;
  }

  for (std::size_t j = 0; j < arm_joints_; ++j) state_.commanded[j] = setpoint_.position[j];
  state_.commanded[arm_joints_] = gripper_target_;
  last_cycle_ = now;
  state_.motion = motion_;
  state_.active_trajectory = trajectory_running_ ? executor_->trajectory().id : 0;
  state_.max_tracking_error = max_tracking_error_;
}

bool ControlCore::read_step(Clock::time_point now) noexcept {
  const auto& wire = bus_.wire_times();
  // Where the period cannot hold the read and an extra exchange together, an extra that has
  // waited kMaxExtraWait takes the read's place once (the state is then a cycle old).
  const Clock::time_point start = Clock::now();
  const bool holds_both =
      start + wire.state_read + wire.small_exchange + 2 * kTurnaround <= bus_end_;
  const Extra waiting = wanted_extra();
  if (!holds_both && waiting != Extra::kNone &&
      seconds(now, extra_waiting_since_) > kMaxExtraWait) {
    for (std::size_t i = 0; i < state_.servos; ++i) readings_[i].fresh = false;
    busy_until_ = start;
    const Clock::time_point end = bus_end_;
    bus_end_ = end - wire.arm_goal_write;  // the goal write still fits after it
    run_extra(waiting, now);
    bus_end_ = end;
    extra_waiting_since_ = now;
    ++reads_given_way_;
    return true;
  }
  // Over in time for the goal write to follow within the period; a cycle that began late
  // still gives the replies their wire time (it overruns rather than reading nothing).
  read(now, std::max(bus_end_ - wire.arm_goal_write, start + wire.state_read + kTurnaround));
  count_misses(now);
  watch_hardware_errors(now);
  return false;
}

void ControlCore::read(Clock::time_point now, Clock::time_point deadline) noexcept {
  (void)bus_.read_state(std::span<ServoReading>(readings_.data(), state_.servos), deadline);
  state_.stamp_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(now.time_since_epoch()).count();
  for (std::size_t i = 0; i < state_.servos; ++i) {
    if (bus_.read_each_cycle(i)) state_.responding[i] = readings_[i].fresh;
  }
  for (std::size_t j = 0; j < config_.joints.size() && j < kMaxJoints; ++j) {
    const std::size_t k = bus_.joint_servo(j);
    const ServoReading& r = readings_[k];
    if (!r.fresh) continue;
    const JointConfig& jc = config_.joints[j];
    state_.position[j] = jc.to_radians(r.position);
    state_.velocity[j] = jc.direction * r.velocity * kRadPerSecPerVelocityUnit;
    const bool xm = config_.servos[k].model->has_current_sensing;
    state_.effort[j] = jc.direction * r.current / (xm ? kXmStallCurrentUnits : kXlFullLoadUnits);
  }
}

void ControlCore::count_misses(Clock::time_point now) noexcept {
  // A servo that misses a read keeps its last values, and they age; the fault comes when
  // one servo has missed read_failures_to_fault cycles in a row and has been silent for
  // read_silence_to_fault (at a high rate the cycles alone would make a short stall of the
  // machine a fault). A servo that is rebooting is expected to be silent.
  const bool rebooting = procedure_.step == Step::kRebootWait;
  int worst_misses = 0;
  std::size_t worst = 0;
  double oldest = 0;
  for (std::size_t i = 0; i < state_.servos; ++i) {
    if (!bus_.read_each_cycle(i)) continue;  // watched by the health reads
    if (readings_[i].fresh) {
      misses_[i] = 0;
      last_fresh_[i] = now;
    } else {
      ++misses_[i];
    }
    state_.misses[i] = static_cast<std::uint32_t>(misses_[i]);
    if (rebooting && i == procedure_.servo) continue;
    if (misses_[i] > worst_misses) {
      worst_misses = misses_[i];
      worst = i;
    }
    oldest = std::max(oldest, silent_for(i, now));
  }
  consecutive_failures_ = worst_misses;
  state_.age = oldest;
  if (consecutive_failures_ >= config_.controller.read_failures_to_fault &&
      silent_for(worst, now) >= config_.controller.read_silence_to_fault)
    enter_fault(StateSnapshot::FaultReason::kReadFailures, worst);
}

double ControlCore::silent_for(std::size_t i, Clock::time_point now) const noexcept {
  return last_fresh_[i] == Clock::time_point{} ? 1e9 : seconds(now, last_fresh_[i]);
}

void ControlCore::enter_fault(StateSnapshot::FaultReason why, std::size_t servo) noexcept {
  if (state_.lifecycle == Lifecycle::kFault || state_.lifecycle == Lifecycle::kUnconfigured) return;
  end_trajectory(TrajectoryEvent::State::kAborted, TrajectoryEvent::Reason::kFault);
  motion_ = Motion::kHold;
  state_.lifecycle = Lifecycle::kFault;
  state_.fault = why;
  state_.fault_servo = state_.servo_id[servo];
  state_.fault_misses = static_cast<std::uint32_t>(misses_[servo]);
}

void ControlCore::watch_hardware_errors(Clock::time_point now) noexcept {
  for (std::size_t i = 0; i < state_.servos; ++i) {
    if (readings_[i].fresh) note_status(i, readings_[i].error, now);
  }
}

void ControlCore::note_status(std::size_t i, std::uint8_t error, Clock::time_point now) noexcept {
  // The alert bit of a status says an error is latched; which one is read when the period
  // has room (the extra exchange). The motion stops at once.
  if ((error & dxl::kAlertBit) == 0) {
    known_hw_error_[i] = 0;
    alert_[i] = false;
    state_.hardware_error[i] = 0;
    return;
  }
  if (known_hw_error_[i] != 0 || alert_[i]) return;
  alert_[i] = true;
  if (trajectory_running_) {
    hw_event_ = event(TrajectoryEvent::State::kAborted, TrajectoryEvent::Reason::kHardwareError);
    hw_event_.servo_id = state_.servo_id[i];
    hw_event_pending_ = true;
    hw_event_wait_ = 0;
    trajectory_running_ = false;
  }
  if (motion_ != Motion::kHold) begin_stop(now, TrajectoryEvent::Reason::kHardwareError);
}

ControlCore::Extra ControlCore::wanted_extra() const noexcept {
  switch (procedure_.step) {
    case Step::kTorque:
    case Step::kReboot:
    case Step::kRestoreProfile:
    case Step::kRestoreTorque:
      return Extra::kProcedure;
    case Step::kRebootWait:
      // A servo outside the state read is asked whether it is back.
      if (!bus_.read_each_cycle(procedure_.servo)) return Extra::kProcedure;
      break;
    case Step::kNone:
      break;
  }
  for (std::size_t i = 0; i < state_.servos; ++i) {
    if (alert_[i]) return Extra::kHardwareError;
  }
  return health_due_ ? Extra::kHealth : Extra::kNone;
}

bool ControlCore::fits(Extra e) const noexcept {
  const auto& wire = bus_.wire_times();
  // A Sync Write has no reply to wait for; the others do.
  if (e == Extra::kProcedure && procedure_.step == Step::kTorque)
    return busy_until_ + wire.torque_write <= bus_end_;
  return busy_until_ + wire.small_exchange + kTurnaround <= bus_end_;
}

void ControlCore::run_extra(Extra e, Clock::time_point now) noexcept {
  ++extra_done_;
  switch (e) {
    case Extra::kProcedure:
      run_procedure(now);
      break;
    case Extra::kHardwareError:
      read_hardware_error();
      break;
    case Extra::kHealth:
      read_health(now);
      break;
    case Extra::kNone:
      break;
  }
}

void ControlCore::read_hardware_error() noexcept {
  for (std::size_t i = 0; i < state_.servos; ++i) {
    if (!alert_[i]) continue;
    std::uint8_t bits = 0;
    if (!bus_.read_hardware_error(i, bits, bus_end_) || bits == 0) return;  // again next cycle
    known_hw_error_[i] = bits;
    alert_[i] = false;
    state_.hardware_error[i] = bits;
    if (hw_event_pending_ && hw_event_.servo_id == state_.servo_id[i]) {
      hw_event_.hardware_bits = bits;
      push_event(hw_event_);
      hw_event_pending_ = false;
    }
    return;
  }
}

void ControlCore::read_health(Clock::time_point now) noexcept {
  // Voltage and temperature change slowly: one servo every tenth of a second. For a servo
  // outside the state read these reads are also how it is seen answering.
  health_due_ = false;
  const std::size_t i = health_next_;
  health_next_ = (health_next_ + 1) % state_.servos;
  std::uint16_t volts = 0;
  std::uint8_t temp = 0;
  std::uint8_t error = 0;
  const bool ok = bus_.read_health(i, volts, temp, error, bus_end_);
  if (ok) {
    if (!bus_.read_each_cycle(i)) last_fresh_[i] = now;
    state_.voltage[i] = volts;
    state_.temperature[i] = temp;
    note_status(i, error, now);
  }
  if (bus_.read_each_cycle(i)) {
    // Seen answering by the state read; a lost health reply only costs time. A servo whose
    // health was never read is asked again the next cycle, so a fresh state is whole soon.
    if (!ok && state_.voltage[i] == 0) {
      health_next_ = i;
      health_due_ = true;
    }
    return;
  }
  state_.responding[i] = ok;
  misses_[i] = ok ? 0 : misses_[i] + 1;
  state_.misses[i] = static_cast<std::uint32_t>(misses_[i]);
  if (ok) return;
  // Unanswered (a silent servo, or a reply squeezed out by the period): asked again the next
  // cycle, and the fault comes after as many tries as a servo of the state read may miss.
  health_next_ = i;
  health_due_ = true;
  if (misses_[i] >= config_.controller.read_failures_to_fault &&
      silent_for(i, now) >= config_.controller.read_silence_to_fault)
    enter_fault(StateSnapshot::FaultReason::kNoHealthAnswer, i);
}

std::int16_t ControlCore::gripper_pwm() noexcept {
  const double open_sign = config_.gripper.open_pwm >= 0 ? 1.0 : -1.0;
  const double limit = gripper_effort_ * kFullPwm;
  double pwm = 0;
  switch (gripper_mode_) {
    case GripperMode::kIdle:
      pwm = 0;
      break;
    case GripperMode::kOpen:
      pwm = open_sign * limit;
      break;
    case GripperMode::kClose:
      pwm = -open_sign * limit;
      break;
    case GripperMode::kPosition: {
      const double err = gripper_target_ - state_.position[arm_joints_];
      pwm = std::clamp(open_sign * kGripperGain * err * kFullPwm, -limit, limit);
      break;
    }
  }
  return static_cast<std::int16_t>(std::lround(pwm));
}

Setpoint ControlCore::update(Clock::time_point now) noexcept {
  if (motion_ != Motion::kHold && motion_ != Motion::kStopping &&
      (!commander_present_ || seconds(now, last_client_) > config_.controller.watchdog_timeout)) {
    begin_stop(now, TrajectoryEvent::Reason::kWatchdog);
  }
  Setpoint next = setpoint_;
  if (motion_ == Motion::kTrajectory) follow_trajectory(now, next);
  if (motion_ == Motion::kStopping) {
    const double elapsed = seconds(now, stop_start_);
    bool resting = true;
    for (std::size_t j = 0; j < arm_joints_; ++j) {
      const SegmentSample s =
          brake(stop_from_.position[j], stop_from_.velocity[j], limits_.acceleration[j], elapsed);
      next.position[j] = s.p;
      next.velocity[j] = s.v;
      next.acceleration[j] = s.a;
      resting = resting && s.v == 0;
    }
    if (resting) motion_ = Motion::kHold;
  } else if (motion_ == Motion::kHold) {
    for (std::size_t j = 0; j < arm_joints_; ++j) {
      next.velocity[j] = 0;
      next.acceleration[j] = 0;
    }
  }
  return next;
}

void ControlCore::follow_trajectory(Clock::time_point now, Setpoint& next) noexcept {
  const TrajectoryExecutor& ex = *executor_;
  const Trajectory& t = ex.trajectory();
  const double elapsed = seconds(now, trajectory_start_);
  ex.sample(elapsed, next);
  const double path_tol =
      t.path_tolerance > 0 ? t.path_tolerance : config_.controller.path_tolerance;
  bool broke = false;
  std::size_t broke_joint = 0;
  for (std::size_t j = 0; j < arm_joints_; ++j) {
    if (!t.active[j] || !readings_[bus_.joint_servo(j)].fresh) continue;
    // Compare with the goal sent last cycle: the servo is tracking that one now.
    const double err = std::abs(setpoint_.position[j] - state_.position[j]);
    max_tracking_error_ = std::max(max_tracking_error_, err);
    if (err > path_tol && !broke) {
      broke = true;
      broke_joint = j;
    }
  }
  if (broke && trajectory_running_) {
    TrajectoryEvent e =
        event(TrajectoryEvent::State::kAborted, TrajectoryEvent::Reason::kPathTolerance);
    e.joint = broke_joint;
    push_event(e);
    trajectory_running_ = false;
    begin_stop(now, TrajectoryEvent::Reason::kPathTolerance);
  } else if (elapsed >= ex.duration()) {
    finish_if_at_goal(elapsed);
  }
}

void ControlCore::finish_if_at_goal(double elapsed) noexcept {
  const TrajectoryExecutor& ex = *executor_;
  const Trajectory& t = ex.trajectory();
  const double goal_tol =
      t.goal_tolerance > 0 ? t.goal_tolerance : config_.controller.goal_tolerance;
  const double goal_time =
      t.goal_time_tolerance > 0 ? t.goal_time_tolerance : config_.controller.goal_time_tolerance;
  double worst = 0;
  for (std::size_t j = 0; j < arm_joints_; ++j) {
    if (t.active[j])
      worst = std::max(worst, std::abs(t.points[t.size - 1].position[j] - state_.position[j]));
  }
  if (worst > goal_tol && elapsed <= ex.duration() + goal_time) return;
  const bool ok = worst <= goal_tol;
  TrajectoryEvent e =
      event(ok ? TrajectoryEvent::State::kSucceeded : TrajectoryEvent::State::kAborted,
            ok ? TrajectoryEvent::Reason::kNone : TrajectoryEvent::Reason::kGoalTolerance);
  e.final_error = worst;
  if (trajectory_running_) push_event(e);
  trajectory_running_ = false;
  motion_ = Motion::kHold;
}

void ControlCore::write(Clock::time_point now, Setpoint& next, GoalWrite mode) noexcept {
  // Safety: a finite setpoint inside the limits that never steps faster than the velocity
  // limit over the time since the last cycle.
  const double interval = last_cycle_ == Clock::time_point{}
                              ? dt_
                              : std::clamp(seconds(now, last_cycle_), 0.0, 2 * dt_);
  bool finite = true;
  for (std::size_t j = 0; j < arm_joints_; ++j) {
    finite = finite && std::isfinite(next.position[j]) && std::isfinite(next.velocity[j]) &&
             std::isfinite(next.acceleration[j]);
  }
  if (!finite) {
    // Cannot happen for a validated trajectory; if it does, hold the last good setpoint.
    end_trajectory(TrajectoryEvent::State::kAborted, TrajectoryEvent::Reason::kHeld);
    next = setpoint_;
    for (std::size_t j = 0; j < arm_joints_; ++j) next.velocity[j] = next.acceleration[j] = 0;
    motion_ = Motion::kHold;
  }
  std::array<std::int32_t, kMaxJoints> goals{};
  for (std::size_t j = 0; j < arm_joints_; ++j) {
    const double max_step = limits_.velocity[j] * interval;
    double p = std::clamp(next.position[j], limits_.lower[j], limits_.upper[j]);
    p = std::clamp(p, setpoint_.position[j] - max_step, setpoint_.position[j] + max_step);
    next.position[j] = p;
    goals[j] = goal_counts(j, p);
  }
  setpoint_ = next;
  const std::int16_t pwm = gripper_pwm();
  const bool unchanged = goals_written_ && pwm == last_pwm_ && goals == last_goals_;
  if (mode == GoalWrite::kGiveWay || (mode == GoalWrite::kUnlessUnchanged && unchanged)) {
    // Not written: the next write compares with what the servos really have.
    if (!unchanged) goals_written_ = false;
    return;
  }
  goals_written_ =
      bus_.write_goals(std::span<const std::int32_t>(goals.data(), arm_joints_), pwm, bus_end_);
  last_goals_ = goals;
  last_pwm_ = pwm;
  busy_until_ = Clock::now() + bus_.wire_times().goal_write;
}

std::int32_t ControlCore::goal_counts(std::size_t joint, double position) const noexcept {
  const double counts = config_.joints[joint].to_counts(position);
  return static_cast<std::int32_t>(std::clamp(std::lround(counts), 0L, 4095L));
}

// --- procedures over cycles ------------------------------------------------------------

void ControlCore::run_procedure(Clock::time_point now) noexcept {
  using Code = CommandResult::Code;
  using Why = CommandResult::Why;
  Procedure& p = procedure_;
  switch (p.step) {
    case Step::kTorque:
      if (torque_target_ && !goals_written_) break;  // the goals first: next cycle
      if (!bus_.set_torque(torque_target_, bus_end_)) {
        finish_procedure(Code::kBusError, Why::kNoAnswer);
        break;
      }
      torque_on_ = torque_target_;
      if (state_.lifecycle != Lifecycle::kFault)
        state_.lifecycle = torque_target_ ? Lifecycle::kActive : Lifecycle::kTorqueOff;
      finish_procedure(Code::kOk, Why::kNone);
      break;
    case Step::kReboot:
      if (bus_.reboot(p.servo, bus_end_)) {
        p.step = Step::kRebootWait;
        p.until = now + kRebootTime;
        state_.rebooting = state_.servo_id[p.servo];
      } else if (++p.tries >= kProcedureTries) {
        finish_procedure(Code::kBusError, Why::kRebootNoAnswer);
      }
      break;
    case Step::kRestoreProfile: {
      // RAM settings are back at their defaults after a reboot; the EEPROM ones persist.
      const std::uint16_t address =
          p.restore_index == 0 ? dxl::reg::kProfileAcceleration : dxl::reg::kProfileVelocity;
      if (bus_.write_register(p.servo, address, 0, 4, bus_end_)) {
        p.tries = 0;
        if (++p.restore_index < 2) break;
        if (!p.torque_after) {
          finish_procedure(Code::kOk, Why::kNone);
          break;
        }
        // Torque back on where the arm is now, its goal written first.
        hold_here();
        goals_written_ = false;
        p.step = Step::kRestoreTorque;
      } else if (++p.tries >= kProcedureTries) {
        p.result.address = address;
        finish_procedure(Code::kBusError, Why::kRestoreFailed);
      }
      break;
    }
    case Step::kRestoreTorque:
      if (!goals_written_) break;  // the goal first (a skipped or failed write: next cycle)
      if (bus_.write_register(p.servo, dxl::reg::kTorqueEnable, 1, 1, bus_end_)) {
        finish_procedure(Code::kOk, Why::kNone);
      } else if (++p.tries >= kProcedureTries) {
        p.result.address = dxl::reg::kTorqueEnable;
        finish_procedure(Code::kBusError, Why::kRestoreFailed);
      }
      break;
    case Step::kRebootWait: {
      std::uint16_t volts = 0;
      std::uint8_t temp = 0;
      std::uint8_t error = 0;
      if (bus_.read_health(p.servo, volts, temp, error, bus_end_)) {
        p.step = Step::kRestoreProfile;
        p.restore_index = 0;
        p.tries = 0;
      } else if (now > p.until) {
        finish_procedure(Code::kBusError, Why::kRebootNotBack);
      }
      break;
    }
    case Step::kNone:
      break;
  }
}

void ControlCore::finish_procedure(CommandResult::Code code, CommandResult::Why why) noexcept {
  CommandResult r = procedure_.result;
  r.code = code;
  r.why = why;
  r.lifecycle = state_.lifecycle;
  results_.push(r);
  procedure_ = Procedure{};
  state_.rebooting = 0;
}

bool ControlCore::pop_result(CommandResult& out) noexcept {
  return results_.pop(out);
}

// --- commands --------------------------------------------------------------------------

bool ControlCore::command(const Command& c, TrajectoryExecutor* prepared, Clock::time_point now,
                          CommandResult& r) noexcept {
  r = CommandResult{};
  r.sequence = c.sequence;
  r.session = c.session;
  const bool active = state_.lifecycle == Lifecycle::kActive;
  const bool fault = state_.lifecycle == Lifecycle::kFault;
  const CommandResult::Why not_active =
      fault ? CommandResult::Why::kInFault : CommandResult::Why::kNotActive;
  using K = Command::Kind;
  using Code = CommandResult::Code;
  Refusal refusal;
  switch (c.kind) {
    case K::kTrajectory:
      if (!active || prepared == nullptr) {
        refusal = {Code::kNotAllowed, not_active};
        break;
      }
      refusal = start_trajectory(*prepared, now, r);
      break;
    case K::kHold:
      if (!active) {
        refusal = {Code::kNotAllowed, not_active};
        break;
      }
      end_trajectory(TrajectoryEvent::State::kPreempted, TrajectoryEvent::Reason::kHeld);
      motion_ = Motion::kHold;
      break;
    case K::kStop:
      if (!active) {
        refusal = {Code::kNotAllowed, not_active};
        break;
      }
      end_trajectory(TrajectoryEvent::State::kPreempted, TrajectoryEvent::Reason::kStopped);
      begin_stop(now, TrajectoryEvent::Reason::kStopped);
      break;
    case K::kEmergencyStop:
      refusal = emergency_stop(r);
      break;
    case K::kTorqueOn:
      refusal = fault ? Refusal{Code::kNotAllowed, CommandResult::Why::kInFault} : torque_on(r);
      break;
    case K::kTorqueOff:
      refusal = fault ? Refusal{Code::kNotAllowed, CommandResult::Why::kInFault} : torque_off(r);
      break;
    case K::kGripperOpen:
    case K::kGripperClose:
    case K::kGripperPosition:
      if (!active) {
        refusal = {Code::kNotAllowed, not_active};
        break;
      }
      gripper_effort_ = c.effort > 0 ? std::min(c.effort, 1.0) : config_.controller.gripper_effort;
      gripper_mode_ = c.kind == K::kGripperOpen    ? GripperMode::kOpen
                      : c.kind == K::kGripperClose ? GripperMode::kClose
                                                   : GripperMode::kPosition;
      gripper_target_ = c.position;
      break;
    case K::kRebootServo:
      refusal = reboot_servo(c.servo_id, r);
      break;
    case K::kClearFault:
      if (fault) refusal = clear_fault();
      break;
  }
  if (refusal.refused) {
    r.code = refusal.code;
    r.why = refusal.why;
  } else if (busy()) {
    return false;  // a procedure: the result comes when it is done
  }
  r.lifecycle = state_.lifecycle;
  return true;
}

ControlCore::Refusal ControlCore::start_trajectory(TrajectoryExecutor& prepared,
                                                   Clock::time_point now,
                                                   CommandResult& r) noexcept {
  for (std::size_t i = 0; i < state_.servos; ++i) {
    if (known_hw_error_[i] != 0 || alert_[i]) {
      r.servo_id = state_.servo_id[i];
      r.hardware_bits = known_hw_error_[i];
      return {CommandResult::Code::kNotAllowed, CommandResult::Why::kHardwareError};
    }
  }
  const Rejection rej = prepared.begin(setpoint_, limits_);
  if (!rej.ok()) {
    r.rejection = rej;
    return {CommandResult::Code::kInvalid, CommandResult::Why::kTrajectoryRejected};
  }
  end_trajectory(TrajectoryEvent::State::kPreempted, TrajectoryEvent::Reason::kReplaced);
  executor_ = &prepared;
  // The setpoint it starts from belongs to the last cycle: time runs from there, so the
  // next cycle continues the motion instead of repeating that setpoint.
  trajectory_start_ = last_cycle_ == Clock::time_point{} ? now : std::min(now, last_cycle_);
  motion_ = Motion::kTrajectory;
  trajectory_running_ = true;
  max_tracking_error_ = 0;
  push_event(event(TrajectoryEvent::State::kAccepted, TrajectoryEvent::Reason::kNone));
  push_event(event(TrajectoryEvent::State::kExecuting, TrajectoryEvent::Reason::kNone));
  return {};
}

ControlCore::Refusal ControlCore::emergency_stop(const CommandResult& r) noexcept {
  if (busy()) {
    // The command in progress ends here, and says so.
    finish_procedure(CommandResult::Code::kNotAllowed, CommandResult::Why::kInterrupted);
  }
  end_trajectory(TrajectoryEvent::State::kAborted, TrajectoryEvent::Reason::kStopped);
  motion_ = Motion::kHold;
  gripper_mode_ = GripperMode::kIdle;
  if (config_.controller.emergency_stop == EmergencyStopMode::kTorqueOff) {
    torque_target_ = false;
    procedure_ = Procedure{};
    procedure_.step = Step::kTorque;
    procedure_.result = r;
  }
  return {};
}

ControlCore::Refusal ControlCore::torque_on(const CommandResult& r) noexcept {
  end_trajectory(TrajectoryEvent::State::kAborted, TrajectoryEvent::Reason::kHeld);
  hold_here();
  gripper_mode_ = GripperMode::kIdle;
  goals_written_ = false;
  torque_target_ = true;
  procedure_ = Procedure{};
  procedure_.step = Step::kTorque;
  procedure_.result = r;
  return {};
}

ControlCore::Refusal ControlCore::torque_off(const CommandResult& r) noexcept {
  // The arm would drop mid-motion: stop it first.
  if (motion_ != Motion::kHold)
    return {CommandResult::Code::kNotAllowed, CommandResult::Why::kTorqueOffNotStopped};
  end_trajectory(TrajectoryEvent::State::kAborted, TrajectoryEvent::Reason::kTorqueOff);
  gripper_mode_ = GripperMode::kIdle;
  torque_target_ = false;
  procedure_ = Procedure{};
  procedure_.step = Step::kTorque;
  procedure_.result = r;
  return {};
}

ControlCore::Refusal ControlCore::reboot_servo(std::uint8_t id, const CommandResult& r) noexcept {
  std::size_t index = state_.servos;
  for (std::size_t i = 0; i < state_.servos; ++i) {
    if (state_.servo_id[i] == id) index = i;
  }
  if (index == state_.servos)
    return {CommandResult::Code::kInvalid, CommandResult::Why::kUnknownServo};
  // A rebooting servo lets go of its joint: only while the arm holds still.
  if (motion_ != Motion::kHold)
    return {CommandResult::Code::kNotAllowed, CommandResult::Why::kRebootWhileMoving};
  procedure_ = Procedure{};
  procedure_.step = Step::kReboot;
  procedure_.result = r;
  procedure_.result.servo_id = id;
  procedure_.servo = index;
  procedure_.torque_after = torque_on_ && state_.lifecycle == Lifecycle::kActive;
  return {};
}

ControlCore::Refusal ControlCore::clear_fault() noexcept {
  // The reads go on in the fault state: the last cycle's tells whether the bus answers.
  if (consecutive_failures_ != 0)
    return {CommandResult::Code::kBusError, CommandResult::Why::kNoAnswer};
  hold_here();
  state_.fault = StateSnapshot::FaultReason::kNone;
  state_.fault_servo = 0;
  state_.fault_misses = 0;
  // Back to what the servos were doing: torque on (holding here) or off.
  state_.lifecycle = torque_on_ ? Lifecycle::kActive : Lifecycle::kTorqueOff;
  return {};
}

}  // namespace armlab::controller
