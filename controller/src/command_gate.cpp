#include "armlab/controller/command_gate.hpp"

namespace armlab::controller {

namespace {
using Code = CommandResult::Code;
using Why = CommandResult::Why;

CommandGate::Verdict refuse(Code code, Why why) noexcept {
  CommandGate::Verdict v;
  v.allowed = false;
  v.code = code;
  v.why = why;
  return v;
}

// What an emergency stop's latch holds back: whatever could set the arm or the gripper moving.
bool moves(Command::Kind kind) noexcept {
  using K = Command::Kind;
  return kind == K::kTrajectory || kind == K::kTorqueOn || kind == K::kGripperOpen ||
         kind == K::kGripperClose || kind == K::kGripperPosition;
}
}  // namespace

CommandGate::Verdict CommandGate::admit(Command::Kind kind, const View& view) noexcept {
  using K = Command::Kind;
  const bool active = view.lifecycle == Lifecycle::kActive;
  const bool fault = view.lifecycle == Lifecycle::kFault;
  const Verdict not_active = refuse(Code::kNotAllowed, fault ? Why::kInFault : Why::kNotActive);
  if (view.estop_latched && moves(kind)) return refuse(Code::kNotAllowed, Why::kEstopLatched);
  switch (kind) {
    case K::kTrajectory:
      if (!active || !view.trajectory_given) return not_active;
      if (view.servo_erring) {
        Verdict v = refuse(Code::kNotAllowed, Why::kHardwareError);
        v.servo_id = view.erring_servo;
        v.hardware_bits = view.erring_bits;
        return v;
      }
      return {};
    case K::kHold:
    case K::kStop:
    case K::kGripperOpen:
    case K::kGripperClose:
    case K::kGripperPosition:
      return active ? Verdict{} : not_active;
    case K::kEmergencyStop:
      return {};
    case K::kTorqueOn:
      return fault ? refuse(Code::kNotAllowed, Why::kInFault) : Verdict{};
    case K::kTorqueOff:
      if (fault) return refuse(Code::kNotAllowed, Why::kInFault);
      // The arm would drop mid-motion: stop it first.
      if (view.motion != Motion::kHold) return refuse(Code::kNotAllowed, Why::kTorqueOffNotStopped);
      return {};
    case K::kRebootServo:
      if (!view.servo_known) return refuse(Code::kInvalid, Why::kUnknownServo);
      // A rebooting servo lets go of its joint: only while the arm holds still.
      if (view.motion != Motion::kHold) return refuse(Code::kNotAllowed, Why::kRebootWhileMoving);
      return {};
    case K::kResetEmergencyStop:
      return {};
    case K::kClearFault:
      // The reads go on in the fault state: the last cycle's tells whether the bus answers.
      if (fault && !view.bus_answering) return refuse(Code::kBusError, Why::kNoAnswer);
      return {};
  }
  return {};
}

}  // namespace armlab::controller
