// A typed client of armlab-controller (armlab.controller.v1 over TCP). Commands block until
// the controller acknowledges them; a refusal throws CommandRejected carrying the
// controller's message ("waypoint 3: elbow 1.92 rad exceeds upper limit 1.62 rad"). A
// background thread reads the state stream and, while this client holds the command lock,
// sends heartbeats so the controller's watchdog knows it is alive.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "armlab/common/error.hpp"

namespace armlab::controller::v1 {
class JointState;
class ControllerStatus;
class TrajectoryStatus;
}  // namespace armlab::controller::v1

namespace armlab::host {

class CommandRejected : public Error {
 public:
  CommandRejected(int code, const std::string& message) : Error(message), code_(code) {}
  [[nodiscard]] int code() const noexcept { return code_; }  // armlab.controller.v1.ErrorCode

 private:
  int code_;
};

struct TrajectoryPoint {
  double time_from_start = 0;         // [s]
  std::vector<double> positions;      // [rad]
  std::vector<double> velocities;     // [rad/s] empty or one per joint
  std::vector<double> accelerations;  // [rad/s^2] empty or one per joint
};

struct JointTrajectory {
  enum class Interpolation { kDefault, kLinear, kCubic };
  std::uint64_t id = 0;  // 0: the client picks one
  std::vector<std::string> joint_names;
  std::vector<TrajectoryPoint> points;
  Interpolation interpolation = Interpolation::kDefault;
  double path_tolerance = 0;       // [rad] 0 = controller default
  double goal_tolerance = 0;       // [rad]
  double goal_time_tolerance = 0;  // [s]
};

struct TrajectoryResult {
  std::uint64_t id = 0;
  bool succeeded = false;
  std::string state;  // SUCCEEDED, ABORTED, PREEMPTED
  std::string reason;
  double max_tracking_error = 0;  // [rad]
  double final_error = 0;         // [rad]
};

class ControllerClient {
 public:
  // How long reboot_servo waits for its Ack: a servo's reboot takes about a second, and
  // the controller restores its settings and torque before it acknowledges.
  static constexpr std::chrono::milliseconds kRebootTimeout{6000};

  // Connects and says Hello; `command` asks for the command lock (throws CommandRejected
  // when another client holds it). A controller started with a token challenges the Hello:
  // the client answers with `token` (common/auth.hpp; it never leaves this process) and
  // throws CommandRejected (UNAUTHENTICATED) when it has none or the controller refuses it.
  ControllerClient(const std::string& host, std::uint16_t port, const std::string& name,
                   bool command = true,
                   std::chrono::milliseconds timeout = std::chrono::milliseconds(3000),
                   const std::string& token = {});
  ~ControllerClient();
  ControllerClient(const ControllerClient&) = delete;
  ControllerClient& operator=(const ControllerClient&) = delete;

  // Sends the trajectory and returns its id once accepted.
  std::uint64_t send_trajectory(const JointTrajectory& t);
  // Sends it and waits for its final status (SUCCEEDED, ABORTED or PREEMPTED).
  TrajectoryResult execute(const JointTrajectory& t, std::chrono::milliseconds timeout);
  // The final status of trajectory `id`, waiting up to `timeout`.
  std::optional<TrajectoryResult> wait_result(std::uint64_t id, std::chrono::milliseconds timeout);

  void hold();
  void stop();
  // Stops the arm, with the command lock or not (an observer may send it too). The stop
  // latches in the controller: motion and torque on are refused (NOT_ALLOWED, naming the
  // latch) until reset_emergency_stop(); ControllerStatus.estop_latched says so.
  void emergency_stop();
  // Clears the latch (the arm goes on holding). Needs the command lock, or nobody holding it:
  // else CommandRejected (LOCKED) naming the commander.
  void reset_emergency_stop();
  void set_torque(bool enable);
  void gripper_open(double effort = 0);
  void gripper_close(double effort = 0);
  void gripper_position(double position, double effort = 0);
  // Reboots servo `id` (clears its Hardware Error Status). The controller turns the servo's
  // torque off, reboots it, waits for it to answer, writes its settings again and restores
  // its torque, and acknowledges once all that is done: hence a longer wait than other
  // commands.
  void reboot_servo(std::uint8_t id, std::chrono::milliseconds timeout = kRebootTimeout);
  void clear_fault();
  void set_stream_rate(double hz);
  // Stops the background heartbeat (to test the controller's watchdog).
  void stop_heartbeat();

  // The latest streamed state, waiting for the first one.
  [[nodiscard]] armlab::controller::v1::JointState state();
  [[nodiscard]] armlab::controller::v1::ControllerStatus status();
  // Waits for a JointState newer than now.
  [[nodiscard]] armlab::controller::v1::JointState next_state(std::chrono::milliseconds timeout);
  // Waits for a ControllerStatus newer than now.
  [[nodiscard]] armlab::controller::v1::ControllerStatus next_status(
      std::chrono::milliseconds timeout);
  [[nodiscard]] bool connected() const;

  struct Impl;  // opaque

 private:
  std::unique_ptr<Impl> impl_;
};

// Present arm joint angles from the controller's stream: measured, or the commanded
// setpoint (what a new trajectory starts from) with `commanded`.
[[nodiscard]] std::vector<double> present_joints(ControllerClient& c, std::size_t n,
                                                 bool commanded = false);

// Torque on when the controller has it off (a move or the gripper needs it).
void torque_on_if_off(ControllerClient& c);

// Stops the arm from a fresh connection: connects as an observer named `name` (answering a
// challenge with `token`) and sends EmergencyStop, connecting again when a connection closes
// before its Hello is answered (a controller under a flood of connections closes waiting ones
// to make room) until `budget` has passed. Returns the client, its stop acknowledged, for the
// state that follows. Throws IoError when no connection got through within the budget, and
// CommandRejected when the controller refused (a wrong token).
[[nodiscard]] std::unique_ptr<ControllerClient> connect_and_stop(
    const std::string& host, std::uint16_t port, const std::string& name,
    const std::string& token = {},
    std::chrono::milliseconds budget = std::chrono::milliseconds(2000));

}  // namespace armlab::host
