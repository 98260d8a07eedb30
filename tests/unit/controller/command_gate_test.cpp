// CommandGate without a bus: every command against every lifecycle.
#include "armlab/controller/command_gate.hpp"

#include <gtest/gtest.h>

namespace armlab::controller {
namespace {

using K = Command::Kind;
using Code = CommandResult::Code;
using Why = CommandResult::Why;

CommandGate::View in(Lifecycle lifecycle, Motion motion = Motion::kHold) {
  CommandGate::View v;
  v.lifecycle = lifecycle;
  v.motion = motion;
  v.trajectory_given = true;
  v.servo_known = true;
  v.bus_answering = true;
  return v;
}

TEST(CommandGate, MotionCommandsNeedTorqueOn) {
  for (const K kind : {K::kTrajectory, K::kHold, K::kStop, K::kGripperOpen, K::kGripperClose,
                       K::kGripperPosition}) {
    EXPECT_TRUE(CommandGate::admit(kind, in(Lifecycle::kActive)).allowed) << int(kind);
    const auto off = CommandGate::admit(kind, in(Lifecycle::kTorqueOff));
    EXPECT_FALSE(off.allowed) << int(kind);
    EXPECT_EQ(off.code, Code::kNotAllowed);
    EXPECT_EQ(off.why, Why::kNotActive) << int(kind);
    const auto fault = CommandGate::admit(kind, in(Lifecycle::kFault));
    EXPECT_EQ(fault.why, Why::kInFault) << int(kind);
    EXPECT_FALSE(CommandGate::admit(kind, in(Lifecycle::kUnconfigured)).allowed) << int(kind);
  }
}

TEST(CommandGate, ATrajectoryNeedsItsExecutorAndNoServoInError) {
  CommandGate::View v = in(Lifecycle::kActive);
  v.trajectory_given = false;
  EXPECT_EQ(CommandGate::admit(K::kTrajectory, v).why, Why::kNotActive);
  v = in(Lifecycle::kActive);
  v.servo_erring = true;
  v.erring_servo = 4;
  v.erring_bits = 0x20;
  const auto r = CommandGate::admit(K::kTrajectory, v);
  EXPECT_FALSE(r.allowed);
  EXPECT_EQ(r.code, Code::kNotAllowed);
  EXPECT_EQ(r.why, Why::kHardwareError);
  EXPECT_EQ(r.servo_id, 4);
  EXPECT_EQ(r.hardware_bits, 0x20);
  // A hold is still taken.
  EXPECT_TRUE(CommandGate::admit(K::kHold, v).allowed);
}

TEST(CommandGate, AnEmergencyStopIsAlwaysTaken) {
  for (const Lifecycle l :
       {Lifecycle::kUnconfigured, Lifecycle::kTorqueOff, Lifecycle::kActive, Lifecycle::kFault}) {
    EXPECT_TRUE(CommandGate::admit(K::kEmergencyStop, in(l, Motion::kTrajectory)).allowed)
        << int(l);
  }
}

TEST(CommandGate, TorqueIsNotSwitchedInFaultAndNotTurnedOffWhileMoving) {
  EXPECT_TRUE(CommandGate::admit(K::kTorqueOn, in(Lifecycle::kTorqueOff)).allowed);
  EXPECT_TRUE(CommandGate::admit(K::kTorqueOn, in(Lifecycle::kActive)).allowed);
  EXPECT_EQ(CommandGate::admit(K::kTorqueOn, in(Lifecycle::kFault)).why, Why::kInFault);
  EXPECT_EQ(CommandGate::admit(K::kTorqueOff, in(Lifecycle::kFault)).why, Why::kInFault);
  EXPECT_TRUE(CommandGate::admit(K::kTorqueOff, in(Lifecycle::kActive)).allowed);
  for (const Motion m : {Motion::kTrajectory, Motion::kStopping}) {
    const auto r = CommandGate::admit(K::kTorqueOff, in(Lifecycle::kActive, m));
    EXPECT_EQ(r.code, Code::kNotAllowed);
    EXPECT_EQ(r.why, Why::kTorqueOffNotStopped) << int(m);
  }
}

TEST(CommandGate, ARebootNeedsAKnownServoAndTheArmStill) {
  CommandGate::View v = in(Lifecycle::kFault);
  EXPECT_TRUE(CommandGate::admit(K::kRebootServo, v).allowed) << "in any lifecycle";
  v.servo_known = false;
  const auto unknown = CommandGate::admit(K::kRebootServo, v);
  EXPECT_EQ(unknown.code, Code::kInvalid);
  EXPECT_EQ(unknown.why, Why::kUnknownServo);
  v = in(Lifecycle::kActive, Motion::kTrajectory);
  EXPECT_EQ(CommandGate::admit(K::kRebootServo, v).why, Why::kRebootWhileMoving);
  v.servo_known = false;
  EXPECT_EQ(CommandGate::admit(K::kRebootServo, v).why, Why::kUnknownServo)
      << "the servo is checked first";
}

TEST(CommandGate, ClearFaultNeedsTheBusAnsweringAndIsANoOpOutsideAFault) {
  CommandGate::View v = in(Lifecycle::kFault);
  EXPECT_TRUE(CommandGate::admit(K::kClearFault, v).allowed);
  v.bus_answering = false;
  const auto r = CommandGate::admit(K::kClearFault, v);
  EXPECT_EQ(r.code, Code::kBusError);
  EXPECT_EQ(r.why, Why::kNoAnswer);
  v.lifecycle = Lifecycle::kActive;
  EXPECT_TRUE(CommandGate::admit(K::kClearFault, v).allowed);
}

}  // namespace
}  // namespace armlab::controller
