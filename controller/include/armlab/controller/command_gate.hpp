// The command gate: which command the controller takes in which state. A command the gate
// refuses changes nothing and is answered at once with the code and the reason.
//
//   command               allowed when                         refused with
//   trajectory            kActive, an executor given,          kNotAllowed kNotActive (kInFault),
//                         no servo with a hardware error       kNotAllowed kHardwareError (servo,
//                         bits)
//   hold, stop, gripper   kActive                              kNotAllowed kNotActive (kInFault)
//   emergency stop        always
//   torque on             not kFault                           kNotAllowed kInFault
//   torque off            not kFault, the arm holding still    kNotAllowed kInFault,
//   kTorqueOffNotStopped reboot servo          a known servo, the arm holding still kInvalid
//   kUnknownServo,
//                         (any lifecycle)                      kNotAllowed kRebootWhileMoving
//   clear fault           always (nothing to do outside kFault); in kFault the bus must
//                         answer again                         kBusError kNoAnswer
//   reset emergency stop  always (nothing to do when no stop is latched)
//
// While an emergency stop is latched (View::estop_latched) a trajectory, a gripper command
// and torque on are refused first, with kNotAllowed kEstopLatched; hold, stop, torque off,
// reboots and clear fault are still taken (none of them moves the arm).
//
// Who may command at all (the command lock, one commander at a time) is the socket side's:
// only the commander's commands reach the loop (command_server.cpp).
//
// Owns nothing: a pure function of the command and a view of the controller's state.
// Never allocates, never touches the bus.
#pragma once

#include <cstdint>

#include "armlab/controller/control_types.hpp"

namespace armlab::controller {

class CommandGate {
 public:
  // What the gate looks at.
  struct View {
    Lifecycle lifecycle = Lifecycle::kUnconfigured;
    Motion motion = Motion::kHold;
    bool trajectory_given = false;  // kTrajectory: an executor came with it
    bool servo_known = false;       // kRebootServo: its servo ID is the arm's
    bool bus_answering = false;     // no servo missed the last state read
    bool servo_erring = false;      // some servo has a latched (or alerted) hardware error
    std::uint8_t erring_servo = 0;  // its ID
    std::uint8_t erring_bits = 0;   // its Hardware Error Status (0: not read yet)
    bool estop_latched = false;     // an emergency stop waits for its reset
  };
  struct Verdict {
    bool allowed = true;
    CommandResult::Code code = CommandResult::Code::kOk;
    CommandResult::Why why = CommandResult::Why::kNone;
    std::uint8_t servo_id = 0;  // kHardwareError
    std::uint8_t hardware_bits = 0;
  };

  [[nodiscard]] static Verdict admit(Command::Kind kind, const View& view) noexcept;
};

}  // namespace armlab::controller
