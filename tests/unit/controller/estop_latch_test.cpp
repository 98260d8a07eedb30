// The emergency stop's latch without a bus: what the gate refuses while it holds, what the
// refusal says, and what ControllerStatus reports.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "armlab/common/arm_config.hpp"
#include "armlab/controller/command_codec.hpp"
#include "armlab/controller/command_gate.hpp"
#include "controller.pb.h"

namespace armlab::controller {
namespace {

namespace pb = armlab::controller::v1;
using K = Command::Kind;
using testing::HasSubstr;

const ArmConfig& config() {
  static const ArmConfig c = load_arm_config(ARMLAB_SOURCE_DIR "/config/rx200.yaml");
  return c;
}

CommandGate::View latched(Lifecycle lifecycle) {
  CommandGate::View v;
  v.lifecycle = lifecycle;
  v.trajectory_given = true;
  v.servo_known = true;
  v.bus_answering = true;
  v.estop_latched = true;
  return v;
}

TEST(EstopLatch, MotionAndTorqueOnAreRefusedNamingTheLatch) {
  for (const K kind :
       {K::kTrajectory, K::kGripperOpen, K::kGripperClose, K::kGripperPosition, K::kTorqueOn}) {
    for (const Lifecycle l : {Lifecycle::kActive, Lifecycle::kTorqueOff}) {
      const CommandGate::Verdict v = CommandGate::admit(kind, latched(l));
      EXPECT_FALSE(v.allowed) << int(kind);
      EXPECT_EQ(v.code, CommandResult::Code::kNotAllowed);
      EXPECT_EQ(v.why, CommandResult::Why::kEstopLatched) << int(kind);
    }
  }
  CommandResult r;
  r.code = CommandResult::Code::kNotAllowed;
  r.why = CommandResult::Why::kEstopLatched;
  EXPECT_THAT(result_message(config(), r), HasSubstr("emergency stop is latched"));
  EXPECT_THAT(result_message(config(), r), HasSubstr("ResetEmergencyStop"));
  EXPECT_EQ(result_code(r.code), pb::NOT_ALLOWED);
}

TEST(EstopLatch, WhatDoesNotMoveTheArmIsStillTaken) {
  for (const K kind : {K::kHold, K::kStop, K::kEmergencyStop, K::kTorqueOff, K::kRebootServo,
                       K::kClearFault, K::kResetEmergencyStop})
    EXPECT_TRUE(CommandGate::admit(kind, latched(Lifecycle::kActive)).allowed) << int(kind);
  // And without the latch a trajectory goes as before
  CommandGate::View free = latched(Lifecycle::kActive);
  free.estop_latched = false;
  EXPECT_TRUE(CommandGate::admit(K::kTrajectory, free).allowed);
}

TEST(EstopLatch, TheResetDecodesAndTheStatusReportsTheLatchWithItsReasonAndTime) {
  pb::ClientMessage m;
  m.mutable_reset_emergency_stop();
  const DecodedCommand d = decode_command(config(), m);
  ASSERT_TRUE(d.ok()) << d.error;
  EXPECT_EQ(d.command.kind, K::kResetEmergencyStop);
  LoopState st;
  st.state.estop_latched = true;
  st.state.estop_stamp_ns = 1234567;
  pb::ControllerStatus out;
  fill_controller_status(config(), st, "", out, "emergency stop from 'station' (session 3)");
  EXPECT_TRUE(out.estop_latched());
  EXPECT_EQ(out.estop_stamp_ns(), 1234567);
  EXPECT_EQ(out.estop_reason(), "emergency stop from 'station' (session 3)");
  // And a status without the latch says nothing of one
  st.state.estop_latched = false;
  pb::ControllerStatus clear;
  fill_controller_status(config(), st, "", clear, "emergency stop from 'station' (session 3)");
  EXPECT_FALSE(clear.estop_latched());
  EXPECT_TRUE(clear.estop_reason().empty());
}

}  // namespace
}  // namespace armlab::controller
