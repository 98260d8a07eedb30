#include "armlab/controller/command_codec.hpp"

#include <array>
#include <cmath>
#include <sstream>
#include <utility>

#include "armlab/dxl/protocol.hpp"
#include "controller.pb.h"

namespace armlab::controller {

namespace pb = armlab::controller::v1;

namespace {

// Six significant digits at most (never a 300-digit number); what is not finite by name.
std::string num(double v) {
  if (std::isnan(v)) return "nan";  // never "-nan"
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::ostringstream s;
  s << v;
  return s.str();
}

pb::ControllerStatus::Lifecycle to_pb(Lifecycle l) {
  switch (l) {
    case Lifecycle::kUnconfigured:
      return pb::ControllerStatus::UNCONFIGURED;
    case Lifecycle::kTorqueOff:
      return pb::ControllerStatus::TORQUE_OFF;
    case Lifecycle::kActive:
      return pb::ControllerStatus::ACTIVE;
    case Lifecycle::kFault:
      return pb::ControllerStatus::FAULT;
  }
  return pb::ControllerStatus::LIFECYCLE_UNSPECIFIED;
}

std::string servo_label(const ArmConfig& config, std::uint8_t id) {
  const ServoConfig* sc = config.servo(id);
  return "servo " + std::to_string(id) + (sc != nullptr ? " (" + sc->name + ")" : std::string());
}

// Maps joint_names to arm joint indices: column[j] is the message's column of arm joint j
// (-1: not named). Returns "" or the refusal.
std::string map_joints(const ArmConfig& config, const pb::JointTrajectory& m, Trajectory& t,
                       std::array<int, kMaxJoints>& column) {
  const std::size_t arm = config.arm_joint_count();
  column.fill(-1);
  if (m.joint_names_size() == 0) return "joint_names is empty";
  for (int i = 0; i < m.joint_names_size(); ++i) {
    const std::string& n = m.joint_names(i);
    const std::string at = "joint_names[" + std::to_string(i) + "]: ";
    const int j = config.joint_index(n);
    if (n == config.gripper.joint)
      return at + "'" + n + "' is commanded with GripperCommand, not in trajectories";
    if (j < 0 || static_cast<std::size_t>(j) >= arm) {
      std::string known;
      for (std::size_t k = 0; k < arm; ++k) known += (k ? ", " : "") + config.joints[k].name;
      return at + "unknown joint '" + n + "' (arm joints: " + known + ")";
    }
    const auto index = static_cast<std::size_t>(j);
    if (t.active[index]) return at + "'" + n + "' appears twice";
    t.active[index] = true;
    column[index] = i;
  }
  return "";
}

// Every waypoint has one position per named joint, and velocities / accelerations for all
// or none of them. Returns "" or the refusal.
std::string check_shape(const pb::JointTrajectory& m, bool has_v, bool has_a) {
  if (m.points_size() == 0) return "trajectory has no waypoints";
  if (static_cast<std::size_t>(m.points_size()) > kMaxWaypoints) {
    return "trajectory has " + std::to_string(m.points_size()) + " waypoints; at most " +
           std::to_string(kMaxWaypoints) + " are allowed";
  }
  const int names = m.joint_names_size();
  for (int k = 0; k < m.points_size(); ++k) {
    const pb::Waypoint& w = m.points(k);
    const std::string at = "waypoint " + std::to_string(k) + ": ";
    if (w.positions_size() != names) {
      return at + std::to_string(w.positions_size()) + " positions for " + std::to_string(names) +
             " joints";
    }
    if ((w.velocities_size() > 0) != has_v || (has_v && w.velocities_size() != names))
      return at + "velocities must be given for every joint at every waypoint, or not at all";
    if ((w.accelerations_size() > 0) != has_a || (has_a && w.accelerations_size() != names))
      return at + "accelerations must be given for every joint at every waypoint, or not at all";
  }
  if (has_a && !has_v) return "accelerations need velocities too";
  return "";
}

// The interpolation the message asks for, or from what its waypoints carry.
std::string pick_interpolation(const pb::JointTrajectory& m, bool has_v, bool has_a,
                               Trajectory& t) {
  if (!pb::Interpolation_IsValid(m.interpolation())) {
    return "interpolation " + std::to_string(m.interpolation()) +
           " is not one of DEFAULT, LINEAR, CUBIC";
  }
  switch (m.interpolation()) {
    case pb::INTERPOLATION_LINEAR:
    case pb::INTERPOLATION_CUBIC:
      if (has_v)
        return "interpolation " + pb::Interpolation_Name(m.interpolation()) +
               " takes positions only";
      t.interpolation = m.interpolation() == pb::INTERPOLATION_LINEAR ? Interpolation::kLinear
                                                                      : Interpolation::kCubic;
      return "";
    default:
      t.interpolation = has_a   ? Interpolation::kQuintic
                        : has_v ? Interpolation::kCubicHermite
                                : Interpolation::kCubic;
      return "";
  }
}

// Finite, >= 0 and at most the physical maximum (a larger one would switch the aborts off).
std::string take_tolerances(const pb::JointTrajectory& m, Trajectory& t) {
  struct Tolerance {
    const char* name;
    double value;
    double max;
    const char* unit;
  };
  const Tolerance tolerances[] = {
      {"path_tolerance", m.path_tolerance(), kMaxTolerance, "rad"},
      {"goal_tolerance", m.goal_tolerance(), kMaxTolerance, "rad"},
      {"goal_time_tolerance", m.goal_time_tolerance(), kMaxGoalTimeTolerance, "s"}};
  for (const Tolerance& tol : tolerances) {
    if (!std::isfinite(tol.value) || tol.value < 0)
      return std::string(tol.name) + " " + num(tol.value) + ": tolerances must be finite and >= 0";
    if (tol.value > tol.max) {
      return std::string(tol.name) + " " + num(tol.value) + " " + tol.unit +
             " exceeds the largest allowed, " + num(tol.max) + " " + tol.unit +
             " (0 takes the controller's default)";
    }
  }
  t.path_tolerance = m.path_tolerance();
  t.goal_tolerance = m.goal_tolerance();
  t.goal_time_tolerance = m.goal_time_tolerance();
  return "";
}

void fill_points(const pb::JointTrajectory& m, const std::array<int, kMaxJoints>& column,
                 bool has_v, bool has_a, const JointVector& held, Trajectory& t) {
  t.size = static_cast<std::size_t>(m.points_size());
  for (int k = 0; k < m.points_size(); ++k) {
    const pb::Waypoint& w = m.points(k);
    Waypoint& out = t.points[static_cast<std::size_t>(k)];
    out.time = w.time_from_start();
    for (std::size_t j = 0; j < t.joints; ++j) {
      const int c = column[j];
      out.position[j] = c >= 0 ? w.positions(c) : held[j];
      out.velocity[j] = c >= 0 && has_v ? w.velocities(c) : 0.0;
      out.acceleration[j] = c >= 0 && has_a ? w.accelerations(c) : 0.0;
    }
  }
}

}  // namespace

const char* lifecycle_name(Lifecycle l) noexcept {
  switch (l) {
    case Lifecycle::kUnconfigured:
      return "UNCONFIGURED";
    case Lifecycle::kTorqueOff:
      return "TORQUE_OFF";
    case Lifecycle::kActive:
      return "ACTIVE";
    case Lifecycle::kFault:
      return "FAULT";
  }
  return "?";
}

std::string to_trajectory(const ArmConfig& config, const pb::JointTrajectory& m,
                          const JointVector& held, Trajectory& t) {
  t.id = m.id();
  t.joints = config.arm_joint_count();
  t.active.fill(false);
  std::array<int, kMaxJoints> column{};
  std::string error = map_joints(config, m, t, column);
  if (!error.empty()) return error;
  const bool has_v = m.points_size() > 0 && m.points(0).velocities_size() > 0;
  const bool has_a = m.points_size() > 0 && m.points(0).accelerations_size() > 0;
  if (!(error = check_shape(m, has_v, has_a)).empty()) return error;
  if (!(error = pick_interpolation(m, has_v, has_a, t)).empty()) return error;
  if (!(error = take_tolerances(m, t)).empty()) return error;
  fill_points(m, column, has_v, has_a, held, t);
  return "";
}

std::string decode_trajectory(const ArmConfig& config, const JointLimits& limits, double dt,
                              const pb::JointTrajectory& m, const JointVector& held,
                              Trajectory& out) {
  std::string error = to_trajectory(config, m, held, out);
  if (!error.empty()) return error;
  const Rejection r = validate_waypoints(out, limits, dt);
  return r.ok() ? std::string() : describe(r, config);
}

namespace {

DecodedCommand decode_gripper(const ArmConfig& config, const pb::GripperCommand& g) {
  DecodedCommand d;
  if (!std::isfinite(g.effort()) || g.effort() < 0 || g.effort() > 1) {
    d.error = "gripper effort " + num(g.effort()) + " is outside 0..1";
    return d;
  }
  d.command.effort = g.effort();
  switch (g.action()) {
    case pb::GripperCommand::OPEN:
      d.command.kind = Command::Kind::kGripperOpen;
      return d;
    case pb::GripperCommand::CLOSE:
      d.command.kind = Command::Kind::kGripperClose;
      return d;
    case pb::GripperCommand::POSITION: {
      const JointConfig& gj = *config.joint(config.gripper.joint);
      if (!std::isfinite(g.position()) || g.position() < gj.lower || g.position() > gj.upper) {
        d.error = "gripper position " + num(g.position()) + " rad is outside " + num(gj.lower) +
                  ".." + num(gj.upper) + " rad";
        return d;
      }
      d.command.kind = Command::Kind::kGripperPosition;
      d.command.position = g.position();
      return d;
    }
    default:
      d.error = "gripper action must be OPEN, CLOSE or POSITION";
      return d;
  }
}

}  // namespace

DecodedCommand decode_command(const ArmConfig& config, const pb::ClientMessage& m) {
  DecodedCommand d;
  switch (m.command_case()) {
    case pb::ClientMessage::kHold:
      d.command.kind = Command::Kind::kHold;
      return d;
    case pb::ClientMessage::kStop:
      d.command.kind = Command::Kind::kStop;
      return d;
    case pb::ClientMessage::kEmergencyStop:
      d.command.kind = Command::Kind::kEmergencyStop;
      return d;
    case pb::ClientMessage::kSetTorque:
      d.command.kind =
          m.set_torque().enable() ? Command::Kind::kTorqueOn : Command::Kind::kTorqueOff;
      return d;
    case pb::ClientMessage::kGripper:
      return decode_gripper(config, m.gripper());
    case pb::ClientMessage::kRebootServo:
      if (m.reboot_servo().id() > dxl::kMaxId) {
        d.error = "servo id " + std::to_string(m.reboot_servo().id()) + " is outside 0..252";
        return d;
      }
      d.command.kind = Command::Kind::kRebootServo;
      d.command.servo_id = static_cast<std::uint8_t>(m.reboot_servo().id());
      return d;
    case pb::ClientMessage::kClearFault:
      d.command.kind = Command::Kind::kClearFault;
      return d;
    case pb::ClientMessage::kResetEmergencyStop:
      d.command.kind = Command::Kind::kResetEmergencyStop;
      return d;
    default:
      d.error = "empty message: set one command";
      return d;
  }
}

std::string oversized_error(std::uint64_t length, std::size_t limit) {
  return "message of " + std::to_string(length) + " bytes exceeds the limit of " +
         std::to_string(limit) + " bytes (a trajectory has at most " +
         std::to_string(kMaxWaypoints) + " waypoints)";
}

std::uint64_t leading_sequence(std::string_view head) noexcept {
  constexpr auto kSequenceTag = static_cast<char>(pb::ClientMessage::kSequenceFieldNumber << 3);
  if (head.empty() || head[0] != kSequenceTag) return 0;
  std::uint64_t value = 0;
  for (std::size_t i = 1; i < head.size() && i <= 10; ++i) {
    const auto byte = static_cast<std::uint8_t>(head[i]);
    value |= std::uint64_t{byte & 0x7FU} << (7 * (i - 1));
    if ((byte & 0x80U) == 0) return value;
  }
  return 0;  // cut short: not known
}

std::string stream_rate_error(double hz) {
  if (hz >= 1 && hz <= 1000) return "";
  return "stream rate " + num(hz) + " Hz is outside 1..1000 Hz";
}

std::string version_error(std::uint32_t version) {
  if (version == kProtocolVersion) return "";
  return "protocol_version " + std::to_string(version) +
         " is not supported; this controller speaks " + std::to_string(kProtocolVersion);
}

std::string result_message(const ArmConfig& config, const CommandResult& r) {
  switch (r.why) {
    case CommandResult::Why::kNone:
      return "";
    case CommandResult::Why::kTrajectoryRejected:
      return describe(r.rejection, config);
    case CommandResult::Why::kNotActive:
      return std::string("not allowed while the controller is ") + lifecycle_name(r.lifecycle) +
             ": send SetTorque{enable: true} first";
    case CommandResult::Why::kInFault:
      return "the controller is in FAULT: send ClearFault once the bus answers";
    case CommandResult::Why::kTorqueOffNotStopped:
      return "stop the arm before turning torque off";
    case CommandResult::Why::kUnknownServo:
      return "no such servo on the bus";
    case CommandResult::Why::kNoAnswer:
      return "the servos did not answer";
    case CommandResult::Why::kHardwareError:
      return servo_label(config, r.servo_id) + " has a hardware error (" +
             dxl::describe_hardware_error(r.hardware_bits) +
             "): turn torque off and send RebootServo";
    case CommandResult::Why::kRebootWhileMoving:
      return "a servo lets go of its joint while it reboots: stop the arm first";
    case CommandResult::Why::kRebootNoAnswer:
      return servo_label(config, r.servo_id) + " did not answer the reboot instruction";
    case CommandResult::Why::kRebootNotBack:
      return servo_label(config, r.servo_id) + " did not answer again within 3 s of its reboot";
    case CommandResult::Why::kRestoreFailed: {
      const ServoConfig* sc = config.servo(r.servo_id);
      const dxl::ControlItem* item =
          sc != nullptr ? dxl::find_item(*sc->model, r.address) : nullptr;
      return servo_label(config, r.servo_id) + " rebooted, but writing its " +
             (item != nullptr ? std::string(item->name) : "address " + std::to_string(r.address)) +
             " back failed";
    }
    case CommandResult::Why::kInterrupted:
      return "interrupted by an emergency stop";
    case CommandResult::Why::kEstopLatched:
      return "the emergency stop is latched: nothing moves and torque stays as it is until "
             "ResetEmergencyStop (armlab-host reset-estop)";
  }
  return "";
}

int result_code(CommandResult::Code code) noexcept {
  switch (code) {
    case CommandResult::Code::kOk:
      return pb::OK;
    case CommandResult::Code::kInvalid:
      return pb::INVALID_ARGUMENT;
    case CommandResult::Code::kNotAllowed:
      return pb::NOT_ALLOWED;
    case CommandResult::Code::kBusError:
      return pb::BUS_ERROR;
  }
  return pb::INVALID_ARGUMENT;
}

std::string event_reason(const ArmConfig& config, const TrajectoryEvent& e) {
  const std::string joint =
      e.joint < config.joints.size() ? config.joints[e.joint].name : std::string("?");
  switch (e.reason) {
    case TrajectoryEvent::Reason::kNone:
      return "";
    case TrajectoryEvent::Reason::kPathTolerance:
      return "path tolerance: " + joint +
             " fell behind by more than the tolerance (max tracking error " +
             num(e.max_tracking_error) + " rad)";
    case TrajectoryEvent::Reason::kGoalTolerance:
      return "goal tolerance: " + num(e.final_error) +
             " rad from the goal after the goal time tolerance";
    case TrajectoryEvent::Reason::kHardwareError:
      return servo_label(config, e.servo_id) +
             " hardware error: " + dxl::describe_hardware_error(e.hardware_bits);
    case TrajectoryEvent::Reason::kReplaced:
      return "replaced by a new trajectory";
    case TrajectoryEvent::Reason::kStopped:
      return "stopped";
    case TrajectoryEvent::Reason::kHeld:
      return "hold";
    case TrajectoryEvent::Reason::kWatchdog:
      return "the commanding client went silent: stopped";
    case TrajectoryEvent::Reason::kFault:
      return "the bus stopped answering: fault";
    case TrajectoryEvent::Reason::kTorqueOff:
      return "torque turned off";
  }
  return "";
}

void fill_trajectory_status(const ArmConfig& config, const TrajectoryEvent& e,
                            pb::TrajectoryStatus& out) {
  static constexpr pb::TrajectoryStatus::State kStates[] = {
      pb::TrajectoryStatus::ACCEPTED, pb::TrajectoryStatus::EXECUTING,
      pb::TrajectoryStatus::SUCCEEDED, pb::TrajectoryStatus::ABORTED,
      pb::TrajectoryStatus::PREEMPTED};
  out.set_id(e.id);
  out.set_state(kStates[static_cast<int>(e.state)]);
  out.set_reason(event_reason(config, e));
  out.set_max_tracking_error(e.max_tracking_error);
  out.set_final_error(e.final_error);
}

void fill_joint_state(const ArmConfig& config, const StateSnapshot& x, pb::JointState& out) {
  out.set_stamp_ns(x.stamp_ns);
  out.set_age(x.age);
  for (std::size_t k = 0; k < x.joints && k < config.joints.size(); ++k) {
    pb::JointSample* o = out.add_joints();
    o->set_name(config.joints[k].name);
    o->set_position(x.position[k]);
    o->set_velocity(x.velocity[k]);
    o->set_effort(x.effort[k]);
    o->set_commanded_position(x.commanded[k]);
  }
  for (std::size_t k = 0; k < x.servos; ++k) {
    pb::ServoHealth* h = out.add_servos();
    h->set_id(x.servo_id[k]);
    h->set_temperature(x.temperature[k]);
    h->set_voltage(x.voltage[k] * 0.1);
    h->set_hardware_error(x.hardware_error[k]);
    h->set_hardware_error_text(dxl::describe_hardware_error(x.hardware_error[k]));
    h->set_responding(x.responding[k]);
    h->set_consecutive_misses(x.misses[k]);
  }
}

void fill_controller_status(const ArmConfig& config, const LoopState& st,
                            const std::string& command_client, pb::ControllerStatus& out,
                            const std::string& estop_from) {
  const StateSnapshot& x = st.state;
  out.set_lifecycle(to_pb(x.lifecycle));
  if (x.fault == StateSnapshot::FaultReason::kReadFailures) {
    out.set_fault_reason(servo_label(config, x.fault_servo) + ": no answer for " +
                         std::to_string(x.fault_misses) + " cycles");
  } else if (x.fault == StateSnapshot::FaultReason::kNoHealthAnswer) {
    out.set_fault_reason(servo_label(config, x.fault_servo) + ": no answer to " +
                         std::to_string(x.fault_misses) + " health reads in a row");
  }
  pb::LoopStatistics* l = out.mutable_loop();
  l->set_rate(st.rate);
  l->set_cycles(st.cycles);
  l->set_overruns(st.overruns);
  l->set_period_mean(st.period_mean);
  l->set_jitter_p50(st.jitter_p50);
  l->set_jitter_p99(st.jitter_p99);
  l->set_jitter_max(st.jitter_max);
  l->set_cycle_time_max(st.work_max);
  l->set_read_timeouts(st.bus.servo_timeouts);
  l->set_crc_errors(st.parser.crc_errors);
  l->set_fast_read_fallbacks(st.bus.fast_read_fallbacks);
  l->set_using_fast_sync_read(st.fast_read);
  l->set_consecutive_read_failures(st.consecutive_read_failures);
  l->set_command_latency(
      st.first_goal_latency_ns < 0 ? -1.0 : static_cast<double>(st.first_goal_latency_ns) * 1e-9);
  l->set_extra_exchanges(st.extra_done);
  l->set_extra_deferred(st.extra_deferred);
  l->set_reads_given_way(st.reads_given_way);
  out.set_command_client(command_client);
  out.set_moving(x.motion != Motion::kHold);
  if (x.estop_latched) {
    out.set_estop_latched(true);
    out.set_estop_stamp_ns(x.estop_stamp_ns);
    // Assigned into the string kept from the last message: no allocation once grown.
    if (estop_from.empty())
      out.set_estop_reason("emergency stop");
    else
      out.set_estop_reason(estop_from);
  }
}

}  // namespace armlab::controller
