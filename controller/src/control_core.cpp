#include "armlab/controller/control_core.hpp"

#include <algorithm>
#include <thread>

#include "armlab/common/error.hpp"

namespace armlab::controller {

namespace {
// XM430-W350 stall current at 12 V in Present Current units (2.69 mA); XL430 reports load
// in 0.1 % of its maximum.
constexpr double kXmStallCurrentUnits = 2300.0 / 2.69;
constexpr double kXlFullLoadUnits = 1000.0;

std::array<bool, kMaxServos> state_read_servos(const BusMaster& bus, std::size_t servos) {
  std::array<bool, kMaxServos> in{};
  for (std::size_t i = 0; i < servos && i < kMaxServos; ++i) in[i] = bus.read_each_cycle(i);
  return in;
}
}  // namespace

ControlCore::ControlCore(const ArmConfig& config, BusMaster& bus)
    : config_(config),
      bus_(bus),
      limits_(JointLimits::from(config)),
      dt_(1.0 / config.controller.rate),
      arm_joints_(std::min(config.arm_joint_count(), kMaxJoints - 1)),
      budget_(bus.wire_times(), dt_),
      watch_(config, state_read_servos(bus, config.servos.size())),
      procedures_(state_read_servos(bus, config.servos.size())),
      motion_(config, limits_, arm_joints_),
      limiter_(config, limits_, arm_joints_, dt_),
      gripper_(static_cast<double>(config.gripper.open_pwm), config.controller.gripper_effort) {
  const std::string too_fast = rate_limit_error(config, config.controller.rate, "controller.rate");
  if (!too_fast.empty()) throw ConfigError(too_fast);
  state_.joints = config.joints.size();
  state_.servos = config.servos.size();
  for (std::size_t i = 0; i < state_.servos; ++i) state_.servo_id[i] = config.servos[i].id;
}

void ControlCore::configure() {
  bus_.configure();
  // A first complete read, so that torque on holds where the arm really is.
  for (int attempt = 0; attempt < 50; ++attempt) {
    read(Clock::now(), Clock::now() + std::chrono::milliseconds(50));
    const ServoWatch::Finding f = watch_.after_read(readings_, Clock::now(), ServoWatch::kNone);
    if (f.fault) enter_fault(f.reason, f.servo);  // not yet configured: no fault
    if (watch_.consecutive_failures() == 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (watch_.consecutive_failures() != 0)
    throw Error("the servos answered pings but not the first state read");
  // The servos outside the state read: a first health read each.
  for (std::size_t i = 0; i < state_.servos; ++i) {
    if (bus_.read_each_cycle(i)) continue;
    budget_.set_end(Clock::now() + std::chrono::milliseconds(50));
    watch_.schedule_health(i);
    read_health(Clock::now());
  }
  watch_.schedule_health(0);
  motion_.hold_at(state_.position);
  state_.lifecycle = Lifecycle::kTorqueOff;
  watch_.publish(state_);
}

// --- the cycle -------------------------------------------------------------------------

void ControlCore::cycle(Clock::time_point now, Clock::time_point bus_deadline) noexcept {
  budget_.begin(bus_deadline);
  // 1. Read the servos (now and then an overdue extra exchange takes the read's place).
  const bool read_gave_way = read_or_give_way(now);
  // 2. Check: misses, staleness and alerts; a rebooted servo answering again.
  if (!read_gave_way) check(now);
  procedures_.after_read(readings_[procedures_.servo()].fresh, now, state_.lifecycle);
  watch_.tick(state_.lifecycle == Lifecycle::kFault);
  // 3. Sample: a free arm (torque off) is followed, so that torque on holds it there.
  if (state_.lifecycle == Lifecycle::kTorqueOff) motion_.hold_at(state_.position);
  const Extra extra = read_gave_way ? Extra::kNone : wanted_extra();  // one a cycle
  budget_.busy_from(Clock::now());
  if (driving()) {
    Setpoint next = state_.lifecycle == Lifecycle::kActive ? sample(now) : motion_.setpoint();
    // 4. Limit and 5. write the goals: they give way to the extra exchange when both do
    // not fit and the goals are unchanged, or the extra has waited too long.
    write(now, next,
          budget_.goal_write(extra, procedures_.torque_write_next(), procedures_.goals_must_go(),
                             now));
  }
  extra_if_room(extra, now);
  // 6. Publish.
  motion_.end_cycle(now);
  publish();
}

bool ControlCore::read_or_give_way(Clock::time_point now) noexcept {
  const Clock::time_point start = Clock::now();
  const Extra waiting = wanted_extra();
  if (!budget_.read_gives_way(start, waiting, now)) {
    read(now, budget_.read_deadline(start));
    return false;
  }
  // The period cannot hold the read and the overdue extra together: the extra goes in the
  // read's place once (the state is then a cycle old).
  for (std::size_t i = 0; i < state_.servos; ++i) readings_[i].fresh = false;
  budget_.begin_in_read_place(start);
  run_extra(waiting, now);
  budget_.end_in_read_place(now);
  return true;
}

void ControlCore::read(Clock::time_point now, Clock::time_point deadline) noexcept {
  (void)bus_.read_state(std::span<ServoReading>(readings_.data(), state_.servos), deadline);
  state_.stamp_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(now.time_since_epoch()).count();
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

void ControlCore::check(Clock::time_point now) noexcept {
  // A servo that is rebooting is expected to be silent.
  const ServoWatch::Finding f =
      watch_.after_read(std::span<const ServoReading>(readings_.data(), state_.servos), now,
                        procedures_.silent_servo());
  if (f.fault) enter_fault(f.reason, f.servo);
  for (std::size_t i = 0; i < state_.servos; ++i) {
    if (readings_[i].fresh && watch_.note_status(i, readings_[i].error))
      motion_.hardware_error(state_.servo_id[i], now);
  }
}

Setpoint ControlCore::sample(Clock::time_point now) noexcept {
  MotionGenerator::Fresh fresh{};
  for (std::size_t j = 0; j < arm_joints_; ++j) fresh[j] = readings_[bus_.joint_servo(j)].fresh;
  return motion_.sample(now, state_.position, fresh);
}

void ControlCore::write(Clock::time_point now, Setpoint& next, GoalWrite mode) noexcept {
  SetpointLimiter::Goals goals;
  const double interval = limiter_.interval(now, motion_.last_cycle());
  // Cannot happen for a validated trajectory; if it does, the last good setpoint holds.
  if (!limiter_.limit(motion_.setpoint(), next, interval, goals))
    motion_.abort(TrajectoryEvent::Reason::kHeld);
  motion_.accept(next);
  const std::int16_t pwm = gripper_.pwm(state_.position[arm_joints_]);
  const bool unchanged = goals_written_ && pwm == last_pwm_ && goals == last_goals_;
  if (mode == GoalWrite::kGiveWay || (mode == GoalWrite::kUnlessUnchanged && unchanged)) {
    // Not written: the next write compares with what the servos really have.
    if (!unchanged) goals_written_ = false;
    return;
  }
  goals_written_ = bus_.write_goals(std::span<const std::int32_t>(goals.data(), arm_joints_), pwm,
                                    budget_.end());
  last_goals_ = goals;
  last_pwm_ = pwm;
  budget_.goals_written(Clock::now());
}

void ControlCore::extra_if_room(Extra extra, Clock::time_point now) noexcept {
  const bool ran = extra != Extra::kNone && budget_.fits(extra, procedures_.torque_write_next());
  if (ran) run_extra(extra, now);
  budget_.settle(extra, ran, now);
}

void ControlCore::publish() noexcept {
  const Setpoint& s = motion_.setpoint();
  for (std::size_t j = 0; j < arm_joints_; ++j) state_.commanded[j] = s.position[j];
  state_.commanded[arm_joints_] = gripper_.target();
  state_.motion = motion_.motion();
  state_.active_trajectory = motion_.active_trajectory();
  state_.max_tracking_error = motion_.max_tracking_error();
  state_.rebooting = procedures_.rebooting();
  watch_.publish(state_);
}

void ControlCore::enter_fault(StateSnapshot::FaultReason why, std::size_t servo) noexcept {
  if (state_.lifecycle == Lifecycle::kFault || state_.lifecycle == Lifecycle::kUnconfigured) return;
  motion_.abort(TrajectoryEvent::Reason::kFault);
  state_.lifecycle = Lifecycle::kFault;
  state_.fault = why;
  state_.fault_servo = state_.servo_id[servo];
  state_.fault_misses = static_cast<std::uint32_t>(watch_.misses(servo));
}

// --- the extra exchange ----------------------------------------------------------------

Extra ControlCore::wanted_extra() const noexcept {
  return BusBudget::choose(procedures_.wants_exchange(),
                           watch_.alerted_servo() != ServoWatch::kNone, watch_.health_due());
}

void ControlCore::run_extra(Extra e, Clock::time_point now) noexcept {
  budget_.count_extra();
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

void ControlCore::run_procedure(Clock::time_point now) noexcept {
  const BusProcedures::Exchange x = procedures_.next(goals_written_);
  if (x.kind == BusProcedures::Exchange::Kind::kNone) return;  // the goals first: next cycle
  const bool answered = exchange(x);
  if (procedures_.done(answered, now, state_.lifecycle) ==
      BusProcedures::Outcome::kHoldAndRewriteGoals) {
    motion_.hold_at(state_.position);
    goals_written_ = false;
  }
}

bool ControlCore::exchange(const BusProcedures::Exchange& x) noexcept {
  using Kind = BusProcedures::Exchange::Kind;
  switch (x.kind) {
    case Kind::kTorque:
      return bus_.set_torque(x.enable, budget_.end());
    case Kind::kReboot:
      return bus_.reboot(x.servo, budget_.end());
    case Kind::kHealthRead: {
      std::uint16_t volts = 0;
      std::uint8_t temp = 0;
      std::uint8_t error = 0;
      return bus_.read_health(x.servo, volts, temp, error, budget_.end());
    }
    case Kind::kWriteRegister:
      return bus_.write_register(x.servo, x.address, x.value, x.size, budget_.end());
    case Kind::kNone:
      break;
  }
  return false;
}

void ControlCore::read_hardware_error() noexcept {
  const std::size_t i = watch_.alerted_servo();
  if (i == ServoWatch::kNone) return;
  std::uint8_t bits = 0;
  if (!bus_.read_hardware_error(i, bits, budget_.end()) || bits == 0) return;  // again next cycle
  watch_.hardware_error_read(i, bits);
  motion_.hardware_bits(state_.servo_id[i], bits);
}

void ControlCore::read_health(Clock::time_point now) noexcept {
  // Voltage and temperature change slowly: one servo every tenth of a second. For a servo
  // outside the state read these reads are also how it is seen answering.
  const std::size_t i = watch_.begin_health_read();
  std::uint16_t volts = 0;
  std::uint8_t temp = 0;
  std::uint8_t error = 0;
  const bool ok = bus_.read_health(i, volts, temp, error, budget_.end());
  const ServoWatch::Finding f = watch_.health_read(i, ok, volts, temp, error, now);
  if (f.alert) motion_.hardware_error(state_.servo_id[i], now);
  if (f.fault) enter_fault(f.reason, f.servo);
}

// --- commands --------------------------------------------------------------------------

bool ControlCore::command(const Command& c, TrajectoryExecutor* prepared, Clock::time_point now,
                          CommandResult& r) noexcept {
  r = CommandResult{};
  r.sequence = c.sequence;
  r.session = c.session;
  const std::size_t servo = c.kind == Command::Kind::kRebootServo ? servo_index(c.servo_id) : 0;
  const CommandGate::Verdict v = CommandGate::admit(c.kind, gate_view(prepared != nullptr, servo));
  bool refused = !v.allowed;
  if (refused) {
    r.code = v.code;
    r.why = v.why;
    r.servo_id = v.servo_id;
    r.hardware_bits = v.hardware_bits;
  } else {
    refused = apply(c, prepared, servo, now, r);
  }
  state_.rebooting = procedures_.rebooting();
  if (!refused && busy()) return false;  // a procedure: the result comes when it is done
  r.lifecycle = state_.lifecycle;
  return true;
}

CommandGate::View ControlCore::gate_view(bool trajectory_given, std::size_t servo) const noexcept {
  CommandGate::View view;
  view.lifecycle = state_.lifecycle;
  view.motion = motion_.motion();
  view.trajectory_given = trajectory_given;
  view.servo_known = servo < state_.servos;
  view.bus_answering = watch_.consecutive_failures() == 0;
  view.estop_latched = state_.estop_latched;
  const std::size_t erring = watch_.erring_servo();
  view.servo_erring = erring != ServoWatch::kNone;
  if (view.servo_erring) {
    view.erring_servo = state_.servo_id[erring];
    view.erring_bits = watch_.hardware_error(erring);
  }
  return view;
}

bool ControlCore::apply(const Command& c, TrajectoryExecutor* prepared, std::size_t servo,
                        Clock::time_point now, CommandResult& r) noexcept {
  using K = Command::Kind;
  using Mode = GripperLoop::Mode;
  switch (c.kind) {
    case K::kTrajectory: {
      const Rejection rejection = motion_.start(*prepared, now);
      if (rejection.ok()) break;
      r.rejection = rejection;
      r.code = CommandResult::Code::kInvalid;
      r.why = CommandResult::Why::kTrajectoryRejected;
      return true;
    }
    case K::kHold:
      motion_.hold();
      break;
    case K::kStop:
      motion_.stop(now);
      break;
    case K::kEmergencyStop:
      emergency_stop(r);
      if (!state_.estop_latched) {  // the first stop's time and sender are the latch's
        state_.estop_latched = true;
        state_.estop_stamp_ns =
            std::chrono::duration_cast<std::chrono::nanoseconds>(now.time_since_epoch()).count();
        state_.estop_session = c.session;
      }
      break;
    case K::kTorqueOn:
      torque_on(r);
      break;
    case K::kTorqueOff:
      motion_.abort(TrajectoryEvent::Reason::kTorqueOff);
      gripper_.idle();
      procedures_.torque(false, r);
      break;
    case K::kGripperOpen:
    case K::kGripperClose:
    case K::kGripperPosition:
      gripper_.command(c.kind == K::kGripperOpen    ? Mode::kOpen
                       : c.kind == K::kGripperClose ? Mode::kClose
                                                    : Mode::kPosition,
                       c.effort, c.position);
      break;
    case K::kRebootServo:
      procedures_.reboot(servo, c.servo_id,
                         procedures_.torque_on() && state_.lifecycle == Lifecycle::kActive, r);
      break;
    case K::kClearFault:
      if (state_.lifecycle == Lifecycle::kFault) clear_fault();
      break;
    case K::kResetEmergencyStop:
      state_.estop_latched = false;
      state_.estop_stamp_ns = 0;
      state_.estop_session = 0;
      break;
  }
  return false;
}

void ControlCore::emergency_stop(const CommandResult& r) noexcept {
  procedures_.interrupt(state_.lifecycle);  // the command in progress ends here, and says so
  motion_.abort(TrajectoryEvent::Reason::kStopped);
  gripper_.idle();
  if (config_.controller.emergency_stop == EmergencyStopMode::kTorqueOff)
    procedures_.torque(false, r);
}

void ControlCore::torque_on(const CommandResult& r) noexcept {
  motion_.abort(TrajectoryEvent::Reason::kHeld);
  motion_.hold_at(state_.position);
  gripper_.idle();
  goals_written_ = false;
  procedures_.torque(true, r);
}

void ControlCore::clear_fault() noexcept {
  motion_.hold_at(state_.position);
  state_.fault = StateSnapshot::FaultReason::kNone;
  state_.fault_servo = 0;
  state_.fault_misses = 0;
  // Back to what the servos were doing: torque on (holding here) or off.
  state_.lifecycle = procedures_.torque_on() ? Lifecycle::kActive : Lifecycle::kTorqueOff;
}

std::size_t ControlCore::servo_index(std::uint8_t id) const noexcept {
  std::size_t index = state_.servos;
  for (std::size_t i = 0; i < state_.servos; ++i) {
    if (state_.servo_id[i] == id) index = i;
  }
  return index;
}

}  // namespace armlab::controller
