// The controller cycle's vocabulary, shared by ControlCore and its parts: the lifecycle, the
// commands as the loop receives them and their results, trajectory events, the state
// snapshot published each cycle, and a fixed ring. Plain values: no allocation.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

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
    kResetEmergencyStop,  // clears the emergency stop's latch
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
    kEstopLatched,       // an emergency stop is latched: motion and torque on wait for a reset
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
  // An emergency stop latched (until kResetEmergencyStop): when (monotonic, as stamp_ns; 0
  // when not latched) and the session that sent it.
  bool estop_latched = false;
  std::int64_t estop_stamp_ns = 0;
  std::uint32_t estop_session = 0;
};

}  // namespace armlab::controller
