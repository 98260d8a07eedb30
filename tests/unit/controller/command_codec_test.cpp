// Unit tests of the controller's command codec (controller/src/command_codec.cpp): a valid
// JointTrajectory converts to the expected domain values (joint columns, held joints,
// interpolation, tolerances); every refusal names the waypoint, joint or field and the rule;
// commands, results, events, state and status map to the values the protocol says.
#include "armlab/controller/command_codec.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "controller.pb.h"

namespace armlab::controller {
namespace {

namespace pb = armlab::controller::v1;
using testing::HasSubstr;

const ArmConfig& config() {
  static const ArmConfig c = load_arm_config(ARMLAB_SOURCE_DIR "/config/rx200.yaml");
  return c;
}

constexpr std::size_t kWaist = 0, kShoulder = 1, kElbow = 2, kWristAngle = 3;

// A trajectory over `names` with one waypoint per entry of `positions` at 0.5 s steps.
pb::JointTrajectory trajectory(const std::vector<std::string>& names,
                               const std::vector<std::vector<double>>& positions) {
  pb::JointTrajectory m;
  m.set_id(7);
  for (const std::string& n : names) m.add_joint_names(n);
  double t = 0;
  for (const auto& p : positions) {
    pb::Waypoint* w = m.add_points();
    w->set_time_from_start(t += 0.5);
    for (const double v : p) w->add_positions(v);
  }
  return m;
}

JointVector held() {
  JointVector h{};
  for (std::size_t j = 0; j < h.size(); ++j) h[j] = 0.01 * static_cast<double>(j + 1);
  return h;
}

std::string refusal(const pb::JointTrajectory& m) {
  auto t = std::make_unique<Trajectory>();
  return to_trajectory(config(), m, held(), *t);
}

TEST(CommandCodec, AValidTrajectoryConvertsToTheDomainValues) {
  // Given elbow and waist named out of chain order, positions only, with tolerances
  pb::JointTrajectory m = trajectory({"elbow", "waist"}, {{0.3, -0.2}, {0.4, -0.1}});
  m.set_path_tolerance(0.05);
  m.set_goal_tolerance(0.01);
  m.set_goal_time_tolerance(0.25);
  auto t = std::make_unique<Trajectory>();
  // When converted
  ASSERT_EQ(to_trajectory(config(), m, held(), *t), "");
  // Then each column lands at its joint's index, the others hold the given setpoint
  EXPECT_EQ(t->id, 7U);
  EXPECT_EQ(t->joints, 5U);
  EXPECT_EQ(t->size, 2U);
  EXPECT_TRUE(t->active[kWaist]);
  EXPECT_TRUE(t->active[kElbow]);
  EXPECT_FALSE(t->active[kShoulder]);
  EXPECT_FALSE(t->active[kWristAngle]);
  EXPECT_EQ(t->interpolation, Interpolation::kCubic);
  EXPECT_DOUBLE_EQ(t->points[0].time, 0.5);
  EXPECT_DOUBLE_EQ(t->points[1].time, 1.0);
  EXPECT_DOUBLE_EQ(t->points[0].position[kElbow], 0.3);
  EXPECT_DOUBLE_EQ(t->points[0].position[kWaist], -0.2);
  EXPECT_DOUBLE_EQ(t->points[1].position[kElbow], 0.4);
  EXPECT_DOUBLE_EQ(t->points[1].position[kWaist], -0.1);
  EXPECT_DOUBLE_EQ(t->points[1].position[kShoulder], held()[kShoulder]);
  EXPECT_DOUBLE_EQ(t->points[1].position[kWristAngle], held()[kWristAngle]);
  EXPECT_DOUBLE_EQ(t->points[1].velocity[kElbow], 0.0);
  EXPECT_DOUBLE_EQ(t->path_tolerance, 0.05);
  EXPECT_DOUBLE_EQ(t->goal_tolerance, 0.01);
  EXPECT_DOUBLE_EQ(t->goal_time_tolerance, 0.25);
  // And it passes the limits
  EXPECT_EQ(decode_trajectory(config(), JointLimits::from(config()), 0.005, m, held(), *t), "");
}

TEST(CommandCodec, TheInterpolationFollowsTheFieldsGiven) {
  auto t = std::make_unique<Trajectory>();
  pb::JointTrajectory m = trajectory({"waist"}, {{0.1}, {0.2}});
  m.set_interpolation(pb::INTERPOLATION_LINEAR);
  ASSERT_EQ(to_trajectory(config(), m, held(), *t), "");
  EXPECT_EQ(t->interpolation, Interpolation::kLinear);
  m.set_interpolation(pb::INTERPOLATION_DEFAULT);
  for (auto& w : *m.mutable_points()) w.add_velocities(0.25);
  ASSERT_EQ(to_trajectory(config(), m, held(), *t), "");
  EXPECT_EQ(t->interpolation, Interpolation::kCubicHermite);
  EXPECT_DOUBLE_EQ(t->points[1].velocity[kWaist], 0.25);
  for (auto& w : *m.mutable_points()) w.add_accelerations(-1.5);
  ASSERT_EQ(to_trajectory(config(), m, held(), *t), "");
  EXPECT_EQ(t->interpolation, Interpolation::kQuintic);
  EXPECT_DOUBLE_EQ(t->points[0].acceleration[kWaist], -1.5);
}

TEST(CommandCodec, RefusedJointNamesSayWhichAndWhy) {
  EXPECT_EQ(refusal(trajectory({}, {{}})), "joint_names is empty");
  EXPECT_EQ(refusal(trajectory({"waist", "gripper"}, {{0, 0}})),
            "joint_names[1]: 'gripper' is commanded with GripperCommand, not in trajectories");
  EXPECT_EQ(refusal(trajectory({"waist", "knee"}, {{0, 0}})),
            "joint_names[1]: unknown joint 'knee' (arm joints: waist, shoulder, elbow, "
            "wrist_angle, wrist_rotate)");
  EXPECT_EQ(refusal(trajectory({"elbow", "waist", "elbow"}, {{0, 0, 0}})),
            "joint_names[2]: 'elbow' appears twice");
}

TEST(CommandCodec, RefusedWaypointsSayWhichAndWhy) {
  EXPECT_EQ(refusal(trajectory({"waist"}, {})), "trajectory has no waypoints");
  EXPECT_EQ(refusal(trajectory({"waist"}, std::vector<std::vector<double>>(513, {0.0}))),
            "trajectory has 513 waypoints; at most 512 are allowed");
  EXPECT_EQ(refusal(trajectory({"waist", "elbow"}, {{0, 0}, {0}})),
            "waypoint 1: 1 positions for 2 joints");
  pb::JointTrajectory v = trajectory({"waist"}, {{0}, {0.1}});
  v.mutable_points(0)->add_velocities(0.1);
  EXPECT_EQ(
      refusal(v),
      "waypoint 1: velocities must be given for every joint at every waypoint, or not at all");
  pb::JointTrajectory a = trajectory({"waist"}, {{0}, {0.1}});
  for (auto& w : *a.mutable_points()) w.add_accelerations(0);
  EXPECT_EQ(refusal(a), "accelerations need velocities too");
}

TEST(CommandCodec, RefusedFieldsSayWhichAndWhy) {
  pb::JointTrajectory m = trajectory({"waist"}, {{0}, {0.1}});
  m.set_interpolation(static_cast<pb::Interpolation>(7));
  EXPECT_EQ(refusal(m), "interpolation 7 is not one of DEFAULT, LINEAR, CUBIC");
  m.set_interpolation(pb::INTERPOLATION_CUBIC);
  for (auto& w : *m.mutable_points()) w.add_velocities(0);
  EXPECT_EQ(refusal(m), "interpolation INTERPOLATION_CUBIC takes positions only");
  pb::JointTrajectory tol = trajectory({"waist"}, {{0}});
  tol.set_goal_tolerance(-0.1);
  EXPECT_EQ(refusal(tol), "goal_tolerance -0.1: tolerances must be finite and >= 0");
  // And a position beyond a joint's limit is named with the limit
  auto t = std::make_unique<Trajectory>();
  const std::string limit = decode_trajectory(config(), JointLimits::from(config()), 0.005,
                                              trajectory({"elbow"}, {{1.0}, {1.9}}), held(), *t);
  EXPECT_EQ(limit, "waypoint 1: elbow 1.9 rad exceeds upper limit 1.6232 rad");
}

pb::ClientMessage gripper(pb::GripperCommand::Action action, double effort, double position = 0) {
  pb::ClientMessage m;
  m.mutable_gripper()->set_action(action);
  m.mutable_gripper()->set_effort(effort);
  m.mutable_gripper()->set_position(position);
  return m;
}

TEST(CommandCodec, CommandsDecodeToTheLoopsValuesOrAreRefused) {
  pb::ClientMessage torque;
  torque.mutable_set_torque()->set_enable(true);
  EXPECT_EQ(decode_command(config(), torque).command.kind, Command::Kind::kTorqueOn);
  const DecodedCommand open = decode_command(config(), gripper(pb::GripperCommand::OPEN, 0.5));
  ASSERT_TRUE(open.ok()) << open.error;
  EXPECT_EQ(open.command.kind, Command::Kind::kGripperOpen);
  EXPECT_DOUBLE_EQ(open.command.effort, 0.5);
  const DecodedCommand pos =
      decode_command(config(), gripper(pb::GripperCommand::POSITION, 0.2, -0.4));
  ASSERT_TRUE(pos.ok()) << pos.error;
  EXPECT_EQ(pos.command.kind, Command::Kind::kGripperPosition);
  EXPECT_DOUBLE_EQ(pos.command.position, -0.4);
  pb::ClientMessage reboot;
  reboot.mutable_reboot_servo()->set_id(4);
  EXPECT_EQ(decode_command(config(), reboot).command.servo_id, 4);

  EXPECT_EQ(decode_command(config(), gripper(pb::GripperCommand::CLOSE, 1.5)).error,
            "gripper effort 1.5 is outside 0..1");
  EXPECT_EQ(decode_command(config(), gripper(pb::GripperCommand::POSITION, 0, 1.2)).error,
            "gripper position 1.2 rad is outside -0.95..0.9 rad");
  EXPECT_EQ(decode_command(config(), gripper(pb::GripperCommand::ACTION_UNSPECIFIED, 0)).error,
            "gripper action must be OPEN, CLOSE or POSITION");
  reboot.mutable_reboot_servo()->set_id(300);
  EXPECT_EQ(decode_command(config(), reboot).error, "servo id 300 is outside 0..252");
  EXPECT_EQ(decode_command(config(), pb::ClientMessage()).error, "empty message: set one command");
  EXPECT_EQ(stream_rate_error(50), "");
  EXPECT_EQ(stream_rate_error(0.5), "stream rate 0.5 Hz is outside 1..1000 Hz");
  EXPECT_EQ(version_error(kProtocolVersion), "");
  EXPECT_EQ(version_error(2), "protocol_version 2 is not supported; this controller speaks 1");
}

TEST(CommandCodec, ResultsAndEventsAreNamed) {
  CommandResult r;
  r.why = CommandResult::Why::kNotActive;
  r.lifecycle = Lifecycle::kTorqueOff;
  EXPECT_EQ(result_message(config(), r),
            "not allowed while the controller is TORQUE_OFF: send SetTorque{enable: true} first");
  r.why = CommandResult::Why::kHardwareError;
  r.servo_id = 4;
  r.hardware_bits = 0x20;
  EXPECT_THAT(result_message(config(), r), HasSubstr("servo 4 (elbow) has a hardware error ("));
  EXPECT_EQ(result_code(CommandResult::Code::kOk), pb::OK);
  EXPECT_EQ(result_code(CommandResult::Code::kNotAllowed), pb::NOT_ALLOWED);
  EXPECT_EQ(result_code(CommandResult::Code::kBusError), pb::BUS_ERROR);
  EXPECT_STREQ(lifecycle_name(Lifecycle::kFault), "FAULT");

  TrajectoryEvent e;
  e.id = 12;
  e.state = TrajectoryEvent::State::kAborted;
  e.reason = TrajectoryEvent::Reason::kPathTolerance;
  e.joint = kElbow;
  e.max_tracking_error = 0.125;
  pb::TrajectoryStatus s;
  fill_trajectory_status(config(), e, s);
  EXPECT_EQ(s.id(), 12U);
  EXPECT_EQ(s.state(), pb::TrajectoryStatus::ABORTED);
  EXPECT_EQ(s.reason(),
            "path tolerance: elbow fell behind by more than the tolerance (max tracking error "
            "0.125 rad)");
  EXPECT_DOUBLE_EQ(s.max_tracking_error(), 0.125);
}

TEST(CommandCodec, StateAndStatusCarryTheLoopsNumbers) {
  LoopState st;
  st.state.joints = 2;
  st.state.position[1] = -0.5;
  st.state.commanded[1] = -0.45;
  st.state.servos = 1;
  st.state.servo_id[0] = 2;
  st.state.voltage[0] = 121;  // [0.1 V]
  st.state.lifecycle = Lifecycle::kFault;
  st.state.fault = StateSnapshot::FaultReason::kReadFailures;
  st.state.fault_servo = 4;
  st.state.fault_misses = 25;
  st.state.motion = Motion::kTrajectory;
  st.consecutive_read_failures = 25;
  st.first_goal_latency_ns = 2'500'000;
  pb::JointState js;
  fill_joint_state(config(), st.state, js);
  ASSERT_EQ(js.joints_size(), 2);
  EXPECT_EQ(js.joints(1).name(), "shoulder");
  EXPECT_DOUBLE_EQ(js.joints(1).position(), -0.5);
  EXPECT_DOUBLE_EQ(js.joints(1).commanded_position(), -0.45);
  ASSERT_EQ(js.servos_size(), 1);
  EXPECT_EQ(js.servos(0).id(), 2U);
  EXPECT_NEAR(js.servos(0).voltage(), 12.1, 1e-12);
  pb::ControllerStatus cs;
  fill_controller_status(config(), st, "planner", cs);
  EXPECT_EQ(cs.lifecycle(), pb::ControllerStatus::FAULT);
  EXPECT_EQ(cs.fault_reason(), "servo 4 (elbow): no answer for 25 cycles");
  EXPECT_DOUBLE_EQ(cs.loop().command_latency(), 0.0025);
  EXPECT_EQ(cs.command_client(), "planner");
  EXPECT_TRUE(cs.moving());
  st.first_goal_latency_ns = -1;
  fill_controller_status(config(), st, "", cs);
  EXPECT_DOUBLE_EQ(cs.loop().command_latency(), -1.0);
}

}  // namespace
}  // namespace armlab::controller
