// armlab.controller.v1 messages <-> the controller's domain types, pure (no I/O, no state):
// trajectories and commands validated at the door, with refusals that name the waypoint,
// joint or field and the rule; results, trajectory events, state and status as messages.
// The command server (command_server.cpp) is the session logic around it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "armlab/common/arm_config.hpp"
#include "armlab/controller/control_core.hpp"
#include "armlab/controller/control_loop.hpp"
#include "armlab/controller/trajectory.hpp"

namespace armlab::controller::v1 {
class ClientMessage;
class ControllerStatus;
class JointState;
class JointTrajectory;
class TrajectoryStatus;
}  // namespace armlab::controller::v1

namespace armlab::controller {

inline constexpr std::uint32_t kProtocolVersion = 1;

// The encoded size of the largest ClientMessage the controller accepts, an upper bound: a
// JointTrajectory of kMaxWaypoints waypoints over kMaxJoints joints, each with
// time_from_start, positions, velocities and accelerations, every double written as its own
// field (the longer of protobuf's two encodings, 9 bytes), joint names of up to
// kMaxJointNameBytes, and every other field at its longest. About 115 KiB.
inline constexpr std::size_t kMaxJointNameBytes = 64;
[[nodiscard]] constexpr std::size_t largest_client_message() noexcept {
  constexpr std::size_t kDouble = 1 + 8;   // tag + fixed64
  constexpr std::size_t kVarint = 1 + 10;  // tag + the longest varint
  constexpr std::size_t kLength = 1 + 3;   // tag + a length below 2^21
  const std::size_t waypoint = kDouble + 3 * kMaxJoints * kDouble;
  const std::size_t points = kMaxWaypoints * (kLength + waypoint);
  const std::size_t names = kMaxJoints * (kLength + kMaxJointNameBytes);
  const std::size_t trajectory = kVarint + names + points + kVarint + 3 * kDouble;
  return kVarint + kLength + trajectory;  // sequence, then the trajectory field
}

// "UNCONFIGURED", "TORQUE_OFF", "ACTIVE", "FAULT".
[[nodiscard]] const char* lifecycle_name(Lifecycle lifecycle) noexcept;

// Fills `out` from the message: named joints at their arm indices, joints it does not name
// held at `held` [rad], the interpolation its fields ask for. Returns "" or the refusal
// ("waypoint 2: 4 positions for 5 joints", "joint_names[1]: unknown joint 'knee' (...)").
// Checks the message's shape only; validate_waypoints checks the numbers.
[[nodiscard]] std::string to_trajectory(const ArmConfig& config, const v1::JointTrajectory& m,
                                        const JointVector& held, Trajectory& out);

// to_trajectory, then validate_waypoints against `limits` sampled at `dt` [s]; "" or the
// refusal ("waypoint 1: elbow 1.9 rad exceeds upper limit 1.6232 rad").
[[nodiscard]] std::string decode_trajectory(const ArmConfig& config, const JointLimits& limits,
                                            double dt, const v1::JointTrajectory& m,
                                            const JointVector& held, Trajectory& out);

// A command for the loop from a ClientMessage holding hold, stop, emergency_stop, set_torque,
// gripper, reboot_servo, clear_fault or reset_emergency_stop (sequence and session left 0). `error`
// is empty when it decodes, else the refusal (armlab.controller.v1.INVALID_ARGUMENT).
struct DecodedCommand {
  Command command;
  std::string error;
  [[nodiscard]] bool ok() const noexcept { return error.empty(); }
};
[[nodiscard]] DecodedCommand decode_command(const ArmConfig& config, const v1::ClientMessage& m);

// The refusal of a message longer than the server's cap: "message of 53000123 bytes exceeds
// the limit of 262144 bytes (a trajectory has at most 512 waypoints)".
[[nodiscard]] std::string oversized_error(std::uint64_t length, std::size_t limit);
// The sequence number at the start of a ClientMessage's bytes (where protobuf writes field
// 1 first), or 0 when `head` does not start with it.
[[nodiscard]] std::uint64_t leading_sequence(std::string_view head) noexcept;

// "" when `hz` is a stream rate the server accepts (1..1000 Hz), else the refusal.
[[nodiscard]] std::string stream_rate_error(double hz);
// "" for kProtocolVersion, else the refusal.
[[nodiscard]] std::string version_error(std::uint32_t version);

// The Ack's text for a command result from the loop, and its armlab.controller.v1.ErrorCode.
[[nodiscard]] std::string result_message(const ArmConfig& config, const CommandResult& r);
[[nodiscard]] int result_code(CommandResult::Code code) noexcept;

// A trajectory event as a TrajectoryStatus, and its reason as text.
[[nodiscard]] std::string event_reason(const ArmConfig& config, const TrajectoryEvent& e);
void fill_trajectory_status(const ArmConfig& config, const TrajectoryEvent& e,
                            v1::TrajectoryStatus& out);

// The loop's published state as JointState and ControllerStatus (`command_client`: the
// name of the client holding the command lock, "" for none; `estop_from`: the latched
// emergency stop's reason, e.g. "emergency stop from 'armlab-host estop' (session 7)", ""
// when not known).
void fill_joint_state(const ArmConfig& config, const StateSnapshot& x, v1::JointState& out);
void fill_controller_status(const ArmConfig& config, const LoopState& st,
                            const std::string& command_client, v1::ControllerStatus& out,
                            const std::string& estop_from = {});

}  // namespace armlab::controller
