#include "armlab/controller/control_core.hpp"

#include <algorithm>
#include <cmath>
#include <thread>

#include "armlab/common/error.hpp"

namespace armlab::controller {

namespace {
// XM430-W350 stall current at 12 V in Present Current units (2.69 mA); XL430 reports load
// in 0.1 % of its maximum.
constexpr double kXmStallCurrentUnits = 2300.0 / 2.69;
constexpr double kXlFullLoadUnits = 1000.0;
constexpr double kGripperGain = 4.0;  // [1/rad] PWM share per radian of gripper error
constexpr double kFullPwm = 885.0;
}  // namespace

ControlCore::ControlCore(const ArmConfig& config, BusMaster& bus)
    : config_(config),
      bus_(bus),
      limits_(JointLimits::from(config)),
      dt_(1.0 / config.controller.rate),
      arm_joints_(std::min(config.arm_joint_count(), kMaxJoints - 1)) {
  state_.joints = config.joints.size();
  state_.servos = config.servos.size();
  for (std::size_t i = 0; i < state_.servos; ++i) state_.servo_id[i] = config.servos[i].id;
}

void ControlCore::configure() {
  bus_.configure();
  // A first complete read, so that torque on holds where the arm really is.
  for (int attempt = 0; attempt < 20; ++attempt) {
    consecutive_failures_ = 0;
    read(Clock::now());
    if (consecutive_failures_ == 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (consecutive_failures_ != 0)
    throw Error("the servos answered pings but not the first state read");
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
  const std::size_t at = (event_head_ + event_count_) % events_.size();
  events_[at] = e;
  if (event_count_ < events_.size()) {
    ++event_count_;
  } else {
    event_head_ = (event_head_ + 1) % events_.size();  // full: the oldest goes
  }
}

bool ControlCore::pop_event(TrajectoryEvent& out) noexcept {
  if (event_count_ == 0) return false;
  out = events_[event_head_];
  event_head_ = (event_head_ + 1) % events_.size();
  --event_count_;
  return true;
}

void ControlCore::end_trajectory(TrajectoryEvent::State st,
                                 TrajectoryEvent::Reason reason) noexcept {
  if (!trajectory_running_) return;
  TrajectoryEvent e;
  e.id = executors_[active_executor_].trajectory().id;
  e.state = st;
  e.reason = reason;
  e.max_tracking_error = max_tracking_error_;
  push_event(e);
  trajectory_running_ = false;
}

void ControlCore::begin_stop(Clock::time_point now, TrajectoryEvent::Reason reason) noexcept {
  if (trajectory_running_) end_trajectory(TrajectoryEvent::State::kAborted, reason);
  stop_from_ = setpoint_;
  // Braking starts from the last cycle's setpoint, at that cycle's time.
  stop_start_ = last_cycle_ == Clock::time_point{} ? now : std::min(now, last_cycle_);
  motion_ = Motion::kStopping;
}

void ControlCore::read(Clock::time_point now) noexcept {
  const bool complete = bus_.read_state(std::span<ServoReading>(readings_.data(), state_.servos));
  state_.stamp_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(now.time_since_epoch()).count();
  for (std::size_t i = 0; i < state_.servos; ++i) state_.responding[i] = readings_[i].fresh;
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
  // A servo that misses a read keeps its last values, and they age; the fault comes when
  // one servo has missed read_failures_to_fault cycles in a row.
  (void)complete;
  int worst_misses = 0;
  double oldest = 0;
  for (std::size_t i = 0; i < state_.servos; ++i) {
    if (readings_[i].fresh) {
      misses_[i] = 0;
      last_fresh_[i] = now;
    } else {
      ++misses_[i];
    }
    state_.misses[i] = static_cast<std::uint32_t>(misses_[i]);
    worst_misses = std::max(worst_misses, misses_[i]);
    oldest = std::max(oldest,
                      last_fresh_[i] == Clock::time_point{} ? 1e9 : seconds(now, last_fresh_[i]));
  }
  consecutive_failures_ = worst_misses;
  state_.age = oldest;
  if (consecutive_failures_ >= config_.controller.read_failures_to_fault &&
      state_.lifecycle != Lifecycle::kFault && state_.lifecycle != Lifecycle::kUnconfigured) {
    end_trajectory(TrajectoryEvent::State::kAborted, TrajectoryEvent::Reason::kFault);
    motion_ = Motion::kHold;
    state_.lifecycle = Lifecycle::kFault;
    state_.fault = StateSnapshot::FaultReason::kReadFailures;
  }
  // Hardware errors: the alert bit says one is latched; read which.
  for (std::size_t i = 0; i < state_.servos; ++i) {
    const ServoReading& r = readings_[i];
    if (!r.fresh) continue;
    const bool alert = (r.error & dxl::kAlertBit) != 0;
    if (!alert) {
      known_hw_error_[i] = 0;
    } else if (known_hw_error_[i] == 0) {
      std::uint8_t bits = 0;
      if (!bus_.read_hardware_error(i, bits) || bits == 0) continue;  // try again next cycle
      known_hw_error_[i] = bits;
      if (trajectory_running_) {
        TrajectoryEvent e;
        e.id = executors_[active_executor_].trajectory().id;
        e.state = TrajectoryEvent::State::kAborted;
        e.reason = TrajectoryEvent::Reason::kHardwareError;
        e.servo_id = state_.servo_id[i];
        e.hardware_bits = bits;
        e.max_tracking_error = max_tracking_error_;
        push_event(e);
        trajectory_running_ = false;
      }
      if (motion_ != Motion::kHold) begin_stop(now, TrajectoryEvent::Reason::kHardwareError);
    }
    state_.hardware_error[i] = known_hw_error_[i];
  }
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

void ControlCore::cycle(Clock::time_point now) noexcept {
  read(now);
  read_health();
  if (state_.lifecycle == Lifecycle::kTorqueOff) {
    // The arm is free: the setpoint follows it so that torque on holds it there.
    hold_here();
  } else if (state_.lifecycle == Lifecycle::kActive) {
    Setpoint next = update(now);
    write(now, next);
  }
  for (std::size_t j = 0; j < arm_joints_; ++j) state_.commanded[j] = setpoint_.position[j];
  state_.commanded[arm_joints_] = gripper_target_;
  last_cycle_ = now;
  state_.motion = motion_;
  state_.active_trajectory = trajectory_running_ ? executors_[active_executor_].trajectory().id : 0;
  state_.max_tracking_error = max_tracking_error_;
}

void ControlCore::read_health() noexcept {
  // Voltage and temperature change slowly: one servo every tenth of a second.
  const auto health_every =
      static_cast<std::uint64_t>(std::max(1.0, config_.controller.rate / 10.0));
  if (++cycles_ % health_every != 0 || state_.lifecycle == Lifecycle::kFault) return;
  std::uint16_t volts = 0;
  std::uint8_t temp = 0;
  if (bus_.read_health(health_next_, volts, temp)) {
    state_.voltage[health_next_] = volts;
    state_.temperature[health_next_] = temp;
  }
  health_next_ = (health_next_ + 1) % state_.servos;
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
  const TrajectoryExecutor& ex = executors_[active_executor_];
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
    TrajectoryEvent e;
    e.id = t.id;
    e.state = TrajectoryEvent::State::kAborted;
    e.reason = TrajectoryEvent::Reason::kPathTolerance;
    e.joint = broke_joint;
    e.max_tracking_error = max_tracking_error_;
    push_event(e);
    trajectory_running_ = false;
    begin_stop(now, TrajectoryEvent::Reason::kPathTolerance);
  } else if (elapsed >= ex.duration()) {
    finish_if_at_goal(elapsed);
  }
}

void ControlCore::finish_if_at_goal(double elapsed) noexcept {
  const TrajectoryExecutor& ex = executors_[active_executor_];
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
  TrajectoryEvent e;
  e.id = t.id;
  e.state =
      worst <= goal_tol ? TrajectoryEvent::State::kSucceeded : TrajectoryEvent::State::kAborted;
  e.reason =
      worst <= goal_tol ? TrajectoryEvent::Reason::kNone : TrajectoryEvent::Reason::kGoalTolerance;
  e.max_tracking_error = max_tracking_error_;
  e.final_error = worst;
  push_event(e);
  trajectory_running_ = false;
  motion_ = Motion::kHold;
}

void ControlCore::write(Clock::time_point now, Setpoint& next) noexcept {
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
    if (trajectory_running_)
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
  (void)bus_.write_goals(std::span<const std::int32_t>(goals.data(), arm_joints_), gripper_pwm());
}

std::int32_t ControlCore::goal_counts(std::size_t joint, double position) const noexcept {
  const double counts = config_.joints[joint].to_counts(position);
  return static_cast<std::int32_t>(std::clamp(std::lround(counts), 0L, 4095L));
}

CommandResult ControlCore::command(const Command& c, const Trajectory* trajectory,
                                   Clock::time_point now) noexcept {
  CommandResult r;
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
      if (!active || trajectory == nullptr) {
        refusal = {Code::kNotAllowed, not_active};
        break;
      }
      refusal = start_trajectory(*trajectory, now, r);
      break;
    case K::kHold:
      if (!active) {
        refusal = {Code::kNotAllowed, not_active};
        break;
      }
      if (trajectory_running_)
        end_trajectory(TrajectoryEvent::State::kPreempted, TrajectoryEvent::Reason::kHeld);
      motion_ = Motion::kHold;
      break;
    case K::kStop:
      if (!active) {
        refusal = {Code::kNotAllowed, not_active};
        break;
      }
      if (trajectory_running_)
        end_trajectory(TrajectoryEvent::State::kPreempted, TrajectoryEvent::Reason::kStopped);
      begin_stop(now, TrajectoryEvent::Reason::kStopped);
      break;
    case K::kEmergencyStop:
      refusal = emergency_stop();
      break;
    case K::kTorqueOn:
      refusal = fault ? Refusal{Code::kNotAllowed, CommandResult::Why::kInFault} : torque_on();
      break;
    case K::kTorqueOff:
      refusal = fault ? Refusal{Code::kNotAllowed, CommandResult::Why::kInFault} : torque_off();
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
      refusal = reboot_servo(c.servo_id);
      break;
    case K::kClearFault:
      if (fault) refusal = clear_fault(now);
      break;
  }
  if (refusal.refused) {
    r.code = refusal.code;
    r.why = refusal.why;
  }
  r.lifecycle = state_.lifecycle;
  return r;
}

ControlCore::Refusal ControlCore::start_trajectory(const Trajectory& trajectory,
                                                   Clock::time_point now,
                                                   CommandResult& r) noexcept {
  for (std::size_t i = 0; i < state_.servos; ++i) {
    if (known_hw_error_[i] != 0) {
      r.servo_id = state_.servo_id[i];
      r.hardware_bits = known_hw_error_[i];
      return {CommandResult::Code::kNotAllowed, CommandResult::Why::kHardwareError};
    }
  }
  const std::size_t spare = 1 - active_executor_;
  const Rejection rej = executors_[spare].start(trajectory, setpoint_, limits_, dt_);
  if (!rej.ok()) {
    r.rejection = rej;
    return {CommandResult::Code::kInvalid, CommandResult::Why::kTrajectoryRejected};
  }
  if (trajectory_running_)
    end_trajectory(TrajectoryEvent::State::kPreempted, TrajectoryEvent::Reason::kReplaced);
  active_executor_ = spare;
  // The setpoint it starts from belongs to the last cycle: time runs from there, so the
  // next cycle continues the motion instead of repeating that setpoint.
  trajectory_start_ = last_cycle_ == Clock::time_point{} ? now : std::min(now, last_cycle_);
  motion_ = Motion::kTrajectory;
  trajectory_running_ = true;
  max_tracking_error_ = 0;
  TrajectoryEvent e;
  e.id = trajectory.id;
  e.state = TrajectoryEvent::State::kAccepted;
  push_event(e);
  e.state = TrajectoryEvent::State::kExecuting;
  push_event(e);
  return {};
}

ControlCore::Refusal ControlCore::emergency_stop() noexcept {
  if (trajectory_running_)
    end_trajectory(TrajectoryEvent::State::kAborted, TrajectoryEvent::Reason::kStopped);
  motion_ = Motion::kHold;
  gripper_mode_ = GripperMode::kIdle;
  if (config_.controller.emergency_stop == EmergencyStopMode::kTorqueOff) {
    if (!bus_.set_torque(false))
      return {CommandResult::Code::kBusError, CommandResult::Why::kNoAnswer};
    torque_on_ = false;
    if (state_.lifecycle != Lifecycle::kFault) state_.lifecycle = Lifecycle::kTorqueOff;
  }
  return {};
}

ControlCore::Refusal ControlCore::torque_on() noexcept {
  if (trajectory_running_)
    end_trajectory(TrajectoryEvent::State::kAborted, TrajectoryEvent::Reason::kHeld);
  hold_here();
  std::array<std::int32_t, kMaxJoints> goals{};
  for (std::size_t j = 0; j < arm_joints_; ++j) goals[j] = goal_counts(j, setpoint_.position[j]);
  gripper_mode_ = GripperMode::kIdle;
  if (!bus_.write_goals(std::span<const std::int32_t>(goals.data(), arm_joints_), 0) ||
      !bus_.set_torque(true)) {
    return {CommandResult::Code::kBusError, CommandResult::Why::kNoAnswer};
  }
  torque_on_ = true;
  state_.lifecycle = Lifecycle::kActive;
  return {};
}

ControlCore::Refusal ControlCore::torque_off() noexcept {
  // The arm would drop mid-motion: stop it first.
  if (motion_ != Motion::kHold)
    return {CommandResult::Code::kNotAllowed, CommandResult::Why::kTorqueOffNotStopped};
  if (trajectory_running_)
    end_trajectory(TrajectoryEvent::State::kAborted, TrajectoryEvent::Reason::kTorqueOff);
  if (!bus_.set_torque(false))
    return {CommandResult::Code::kBusError, CommandResult::Why::kNoAnswer};
  torque_on_ = false;
  motion_ = Motion::kHold;
  gripper_mode_ = GripperMode::kIdle;
  state_.lifecycle = Lifecycle::kTorqueOff;
  return {};
}

ControlCore::Refusal ControlCore::reboot_servo(std::uint8_t id) noexcept {
  bool known = false;
  for (std::size_t i = 0; i < state_.servos; ++i) known = known || state_.servo_id[i] == id;
  if (!known) return {CommandResult::Code::kInvalid, CommandResult::Why::kUnknownServo};
  // A rebooting servo comes back with torque off and misses reads while it boots.
  if (state_.lifecycle == Lifecycle::kActive)
    return {CommandResult::Code::kNotAllowed, CommandResult::Why::kRebootNeedsTorqueOff};
  if (!bus_.reboot(id)) return {CommandResult::Code::kBusError, CommandResult::Why::kNoAnswer};
  return {};
}

ControlCore::Refusal ControlCore::clear_fault(Clock::time_point now) noexcept {
  consecutive_failures_ = 0;
  read(now);
  if (consecutive_failures_ != 0)
    return {CommandResult::Code::kBusError, CommandResult::Why::kNoAnswer};
  hold_here();
  state_.fault = StateSnapshot::FaultReason::kNone;
  // Back to what the servos were doing: torque on (holding here) or off.
  state_.lifecycle = torque_on_ ? Lifecycle::kActive : Lifecycle::kTorqueOff;
  return {};
}

}  // namespace armlab::controller
