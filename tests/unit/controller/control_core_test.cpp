// The controller's cycle in-process against the emulated servos, on a simulated clock.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "armlab/common/error.hpp"
#include "support/core_fixture.hpp"

namespace armlab::controller {
namespace {

TEST_F(CoreTest, ConfigureFindsTheServosAndStartsWithTorqueOff) {
  core_->configure();
  EXPECT_EQ(core_->state().lifecycle, Lifecycle::kTorqueOff);
  // The arm starts at the sleep pose in the emulator.
  EXPECT_NEAR(core_->state().position[2], config_.sleep[2], 2 * kRadPerCount);
}

TEST_F(CoreTest, TheArmFollowsATrajectoryAndEndsAtTheGoal) {
  core_->configure();
  ASSERT_EQ(send(Command::Kind::kTorqueOn).code, CommandResult::Code::kOk);
  auto traj = move(0.3, 0.6, 2.0);
  ASSERT_EQ(send(Command::Kind::kTrajectory, traj.get()).code, CommandResult::Code::kOk);
  double worst = 0;
  for (int i = 0; i < 500; ++i) {
    run(1);
    // The servo tracks the goal the controller sent: compare with the commanded state.
    worst = std::max(worst, std::abs(core_->state().commanded[2] - truth(2)));
  }
  EXPECT_LT(worst, 0.05) << "largest gap between commanded and emulated elbow";
  EXPECT_NEAR(truth(2), 0.3, 0.005);
  EXPECT_NEAR(truth(0), 0.6, 0.005);
  TrajectoryEvent e;
  bool succeeded = false;
  while (core_->pop_event(e))
    succeeded = succeeded || (e.id == 7 && e.state == TrajectoryEvent::State::kSucceeded);
  EXPECT_TRUE(succeeded);
}

TEST_F(CoreTest, ARejectedTrajectoryLeavesTheArmStill) {
  core_->configure();
  ASSERT_EQ(send(Command::Kind::kTorqueOn).code, CommandResult::Code::kOk);
  run(20);
  const double before = truth(2);
  auto fast = move(1.5, 0.0, 0.05);  // 0.05 s for a large elbow move
  const CommandResult r = send(Command::Kind::kTrajectory, fast.get());
  EXPECT_EQ(r.code, CommandResult::Code::kInvalid);
  EXPECT_TRUE(r.rejection.rule == Rejection::Rule::kVelocityLimit ||
              r.rejection.rule == Rejection::Rule::kAccelerationLimit)
      << describe(r.rejection, config_);
  EXPECT_NE(describe(r.rejection, config_).find("exceeds limit"), std::string::npos)
      << describe(r.rejection, config_);
  run(100);
  EXPECT_NEAR(truth(2), before, 1e-6);
}

TEST_F(CoreTest, CommandsNeedTorqueOn) {
  core_->configure();
  auto traj = move(0.3, 0.0, 2.0);
  const CommandResult r = send(Command::Kind::kTrajectory, traj.get());
  EXPECT_EQ(r.code, CommandResult::Code::kNotAllowed);
  EXPECT_EQ(r.why, CommandResult::Why::kNotActive);
}

TEST_F(CoreTest, OverloadAbortsTheTrajectoryAndNamesTheServo) {
  core_->configure();
  ASSERT_EQ(send(Command::Kind::kTorqueOn).code, CommandResult::Code::kOk);
  auto traj = move(0.3, 0.6, 2.0);
  ASSERT_EQ(send(Command::Kind::kTrajectory, traj.get()).code, CommandResult::Code::kOk);
  run(100);
  hil_.inject_hardware_error(4, dxl::hw_error::kOverload);
  run(100);
  TrajectoryEvent e;
  bool aborted = false;
  while (core_->pop_event(e)) {
    if (e.state == TrajectoryEvent::State::kAborted) {
      aborted = true;
      EXPECT_EQ(e.reason, TrajectoryEvent::Reason::kHardwareError);
      EXPECT_EQ(e.servo_id, 4);
      EXPECT_EQ(e.hardware_bits, dxl::hw_error::kOverload);
    }
  }
  EXPECT_TRUE(aborted);
  EXPECT_EQ(core_->state().hardware_error[3], dxl::hw_error::kOverload);
  // The other joints are at rest.
  const double waist = truth(0);
  run(100);
  EXPECT_NEAR(truth(0), waist, 1e-6);
}

TEST_F(CoreTest, ASilentServoAgesItsStateThenFaults) {
  core_->configure();
  ASSERT_EQ(send(Command::Kind::kTorqueOn).code, CommandResult::Code::kOk);
  hil_.set_silent(5, true);
  run(5);
  EXPECT_GT(core_->state().age, 4 * core_->period() - 1e-9);
  EXPECT_FALSE(core_->state().responding[4]);
  EXPECT_EQ(core_->state().lifecycle, Lifecycle::kActive);
  run(config_.controller.read_failures_to_fault);
  EXPECT_EQ(core_->state().lifecycle, Lifecycle::kFault);
  EXPECT_EQ(send(Command::Kind::kClearFault).code, CommandResult::Code::kBusError);
  hil_.set_silent(5, false);
  run(1);
  EXPECT_EQ(send(Command::Kind::kClearFault).code, CommandResult::Code::kOk);
  EXPECT_EQ(core_->state().lifecycle, Lifecycle::kActive);
}

TEST_F(CoreTest, WatchdogStopsMotionWhenTheClientGoesSilent) {
  core_->configure();
  ASSERT_EQ(send(Command::Kind::kTorqueOn).code, CommandResult::Code::kOk);
  auto traj = move(0.3, 2.0, 4.0);
  ASSERT_EQ(send(Command::Kind::kTrajectory, traj.get()).code, CommandResult::Code::kOk);
  run(200);  // 1 s into the move
  const double seen = t_;
  // The client stops talking: nothing seen since `seen`.
  for (int i = 0; i < 400; ++i) {
    t_ += core_->period();
    port_.set_time(t_);
    hil_.advance(t_);
    core_->client_seen(at(seen), true);
    core_->cycle(at(t_));
  }
  TrajectoryEvent e;
  bool watchdog = false;
  while (core_->pop_event(e)) watchdog = watchdog || e.reason == TrajectoryEvent::Reason::kWatchdog;
  EXPECT_TRUE(watchdog);
  EXPECT_EQ(core_->state().motion, Motion::kHold);
  EXPECT_LT(truth(0), 1.9) << "stopped before the goal";
  EXPECT_NEAR(hil_.joints()[0].velocity, 0.0, 1e-6);
}

TEST_F(CoreTest, TorqueOffFreesTheArmAndTorqueOnHoldsWhereItIs) {
  core_->configure();
  hil_.back_drive("elbow", 0.4, 0.0);
  run(5);
  ASSERT_EQ(send(Command::Kind::kTorqueOn).code, CommandResult::Code::kOk);
  run(50);
  EXPECT_NEAR(truth(2), 0.4, 2 * kRadPerCount) << "torque on holds the hand-moved pose";
  ASSERT_EQ(send(Command::Kind::kTorqueOff).code, CommandResult::Code::kOk);
  EXPECT_EQ(core_->state().lifecycle, Lifecycle::kTorqueOff);
  hil_.back_drive("elbow", 0.1, 0.0);
  run(5);
  EXPECT_NEAR(core_->state().position[2], 0.1, 2 * kRadPerCount);
}

TEST_F(CoreTest, StopBrakesWithinTheAccelerationLimit) {
  core_->configure();
  ASSERT_EQ(send(Command::Kind::kTorqueOn).code, CommandResult::Code::kOk);
  auto traj = move(0.3, 2.5, 3.0);
  ASSERT_EQ(send(Command::Kind::kTrajectory, traj.get()).code, CommandResult::Code::kOk);
  run(300);
  ASSERT_EQ(send(Command::Kind::kStop).code, CommandResult::Code::kOk);
  double prev_v = core_->state().commanded[0];
  double prev_p = core_->state().commanded[0];
  bool first = true;
  double worst_a = 0;
  for (int i = 0; i < 200; ++i) {
    run(1);
    const double p = core_->state().commanded[0];
    const double v = (p - prev_p) / core_->period();
    if (!first) worst_a = std::max(worst_a, std::abs(v - prev_v) / core_->period());
    first = false;
    prev_v = v;
    prev_p = p;
  }
  EXPECT_EQ(core_->state().motion, Motion::kHold);
  EXPECT_LT(worst_a, config_.joints[0].acceleration_limit * 1.05 + 0.5);
}

}  // namespace
}  // namespace armlab::controller

namespace armlab::controller {
namespace {

TEST_F(CoreTest, TorqueOffIsRefusedWhileTheArmMoves) {
  core_->configure();
  ASSERT_EQ(send(Command::Kind::kTorqueOn).code, CommandResult::Code::kOk);
  auto traj = move(0.3, 1.0, 2.0);
  ASSERT_EQ(send(Command::Kind::kTrajectory, traj.get()).code, CommandResult::Code::kOk);
  run(50);
  const CommandResult r = send(Command::Kind::kTorqueOff);
  EXPECT_EQ(r.code, CommandResult::Code::kNotAllowed);
  EXPECT_EQ(r.why, CommandResult::Why::kTorqueOffNotStopped);
  EXPECT_EQ(core_->state().lifecycle, Lifecycle::kActive);
}

TEST_F(CoreTest, AServoWithAHardwareErrorBlocksTrajectoriesUntilRebooted) {
  core_->configure();
  ASSERT_EQ(send(Command::Kind::kTorqueOn).code, CommandResult::Code::kOk);
  hil_.inject_hardware_error(2, dxl::hw_error::kOverheating);
  run(5);
  auto traj = move(0.3, 0.2, 2.0);
  CommandResult r = send(Command::Kind::kTrajectory, traj.get());
  EXPECT_EQ(r.why, CommandResult::Why::kHardwareError);
  EXPECT_EQ(r.servo_id, 2);
  EXPECT_EQ(r.hardware_bits, dxl::hw_error::kOverheating);
  Command reboot;
  reboot.kind = Command::Kind::kRebootServo;
  reboot.servo_id = 2;
  // Holding still, the reboot runs over cycles: the instruction, the servo's boot, its
  // profile registers written back, and torque on again where the arm is.
  ASSERT_EQ(core_->state().motion, Motion::kHold);
  const std::size_t index = 1;  // servo 2 is the second in the arm description
  ASSERT_EQ(core_->state().servo_id[index], 2);
  EXPECT_FALSE(hil_.servos()[index].torque_enabled());  // overheating shuts torque off
  r = send(reboot);
  EXPECT_EQ(r.code, CommandResult::Code::kOk) << static_cast<int>(r.why);
  EXPECT_EQ(r.servo_id, 2);
  EXPECT_EQ(r.lifecycle, Lifecycle::kActive);
  EXPECT_EQ(core_->state().hardware_error[index], 0);
  EXPECT_EQ(core_->state().rebooting, 0);
  EXPECT_TRUE(hil_.servos()[index].torque_enabled());
  EXPECT_EQ(hil_.servos()[index].value(dxl::reg::kProfileVelocity), 0);
  EXPECT_EQ(hil_.servos()[index].value(dxl::reg::kProfileAcceleration), 0);
  EXPECT_EQ(core_->state().lifecycle, Lifecycle::kActive);
  r = send(Command::Kind::kTrajectory, traj.get());
  EXPECT_EQ(r.code, CommandResult::Code::kOk) << static_cast<int>(r.why);
  // A reboot while moving is refused: the servo would let go of its joint.
  run(2);
  EXPECT_EQ(send(reboot).why, CommandResult::Why::kRebootWhileMoving);
}

TEST_F(CoreTest, ARebootOfAServoThatNeverComesBackFailsNamingIt) {
  core_->configure();
  ASSERT_EQ(send(Command::Kind::kTorqueOn).code, CommandResult::Code::kOk);
  Command reboot;
  reboot.kind = Command::Kind::kRebootServo;
  reboot.servo_id = 4;
  hil_.set_silent(4, true);  // servo 4 answers nothing, the reboot included
  const CommandResult r = send(reboot);
  EXPECT_EQ(r.code, CommandResult::Code::kBusError);
  EXPECT_EQ(r.why, CommandResult::Why::kRebootNoAnswer);
  EXPECT_EQ(r.servo_id, 4);
  EXPECT_FALSE(core_->busy());
}

TEST_F(CoreTest, AFaultNamesTheServoThatStoppedAnsweringAndHowLong) {
  core_->configure();
  ASSERT_EQ(send(Command::Kind::kTorqueOn).code, CommandResult::Code::kOk);
  hil_.set_silent(4, true);
  run(config_.controller.read_failures_to_fault);
  EXPECT_EQ(core_->state().lifecycle, Lifecycle::kFault);
  EXPECT_EQ(core_->state().fault_servo, 4);
  EXPECT_EQ(core_->state().fault_misses,
            static_cast<std::uint32_t>(config_.controller.read_failures_to_fault));
}

TEST_F(CoreTest, ASilentServoFaultsOnlyWhenSilentLongEnoughInTimeAsWellAsInCycles) {
  // At a high rate 25 cycles are a few milliseconds, which a stall of the machine can take:
  // the silence must also last read_silence_to_fault. Here 0.2975 s: 59.5 cycles at 200 Hz.
  config_.controller.read_silence_to_fault = 0.2975;
  core_ = std::make_unique<ControlCore>(config_, bus_);
  core_->configure();
  ASSERT_EQ(send(Command::Kind::kTorqueOn).code, CommandResult::Code::kOk);
  hil_.set_silent(4, true);
  run(59);
  EXPECT_EQ(core_->state().lifecycle, Lifecycle::kActive)
      << "59 cycles (0.295 s) silent, fault " << core_->state().fault_misses << " misses";
  hil_.set_silent(4, false);
  run(1);
  EXPECT_EQ(core_->state().lifecycle, Lifecycle::kActive);
  hil_.set_silent(4, true);
  run(60);
  EXPECT_EQ(core_->state().lifecycle, Lifecycle::kFault) << "60 cycles (0.300 s) silent";
  EXPECT_EQ(core_->state().fault_servo, 4);
  EXPECT_EQ(core_->state().fault_misses, 60U);
}

TEST_F(CoreTest, TheShadowServoIsWatchedByHealthReadsAndItsSilenceFaultsNamingIt) {
  core_->configure();
  ASSERT_EQ(send(Command::Kind::kTorqueOn).code, CommandResult::Code::kOk);
  const std::size_t shadow = 2;  // servo 3, shoulder_shadow, follows servo 2
  ASSERT_EQ(core_->state().servo_id[shadow], 3);
  EXPECT_FALSE(bus_.read_each_cycle(shadow));
  EXPECT_TRUE(core_->state().responding[shadow]) << "its first health read at configure";
  // A hardware error on it is seen in a health read's status, then named
  hil_.inject_hardware_error(3, dxl::hw_error::kOverheating);
  const int health_round = 7 * static_cast<int>(config_.controller.rate / 10.0);
  run(health_round + 5);
  EXPECT_EQ(core_->state().hardware_error[shadow], dxl::hw_error::kOverheating);
  // Silent, it is asked again every cycle once a health read goes unanswered, and faults
  // after as many tries as a servo of the state read may miss; the fault names it
  hil_.set_silent(3, true);
  run(health_round + config_.controller.read_failures_to_fault);
  EXPECT_EQ(core_->state().lifecycle, Lifecycle::kFault);
  EXPECT_EQ(core_->state().fault, StateSnapshot::FaultReason::kNoHealthAnswer);
  EXPECT_EQ(core_->state().fault_servo, 3);
  EXPECT_EQ(core_->state().fault_misses,
            static_cast<std::uint32_t>(config_.controller.read_failures_to_fault));
}

TEST_F(CoreTest, AnEmergencyStopInterruptsACommandInProgress) {
  core_->configure();
  ASSERT_EQ(send(Command::Kind::kTorqueOn).code, CommandResult::Code::kOk);
  Command reboot;
  reboot.kind = Command::Kind::kRebootServo;
  reboot.servo_id = 4;
  CommandResult r;
  ASSERT_FALSE(core_->command(reboot, nullptr, at(t_), r));
  ASSERT_TRUE(core_->busy());
  run(1);
  Command stop;
  stop.kind = Command::Kind::kEmergencyStop;
  const bool done = core_->command(stop, nullptr, at(t_), r);
  CommandResult interrupted;
  ASSERT_TRUE(core_->pop_result(interrupted));
  EXPECT_EQ(interrupted.why, CommandResult::Why::kInterrupted);
  EXPECT_EQ(interrupted.servo_id, 4);
  if (!done) {
    for (int i = 0; i < 10 && !core_->pop_result(r); ++i) run(1);
  }
  EXPECT_EQ(r.code, CommandResult::Code::kOk);
  EXPECT_FALSE(core_->busy());
}

TEST_F(CoreTest, AHugeTimeIsRejectedNotTurnedIntoNaN) {
  core_->configure();
  ASSERT_EQ(send(Command::Kind::kTorqueOn).code, CommandResult::Code::kOk);
  auto traj = move(0.3, 0.2, 1e155);
  traj->interpolation = Interpolation::kQuintic;
  EXPECT_EQ(validate_waypoints(*traj, core_->limits(), core_->period()).rule,
            Rejection::Rule::kTooLong);
  const CommandResult r = send(Command::Kind::kTrajectory, traj.get());
  EXPECT_EQ(r.code, CommandResult::Code::kInvalid);
  run(10);
  EXPECT_TRUE(std::isfinite(core_->state().commanded[2]));
}

TEST_F(CoreTest, AnOvershootBetweenWaypointsIsRejected) {
  // Hermite: elbow at 1.5 rad moving at 1 rad/s, then back at 1.5 rad at rest 10 s later:
  // the curve peaks near 3 rad, beyond the 1.62 rad limit.
  auto t = std::make_unique<Trajectory>();
  t->joints = config_.arm_joint_count();
  t->active[2] = true;
  t->interpolation = Interpolation::kCubicHermite;
  t->size = 2;
  t->points[0].time = 1.0;
  t->points[0].position[2] = 1.5;
  t->points[0].velocity[2] = 1.0;
  t->points[1].time = 11.0;
  t->points[1].position[2] = 1.5;
  auto ex = std::make_unique<TrajectoryExecutor>();
  Setpoint from;
  from.position[2] = 0.6;
  const Rejection r = ex->start(*t, from, JointLimits::from(config_));
  EXPECT_EQ(r.rule, Rejection::Rule::kAboveUpperLimit) << describe(r, config_);
  EXPECT_NE(describe(r, config_).find("exceeds upper limit"), std::string::npos)
      << describe(r, config_);
}

TEST_F(CoreTest, At2kHzThe4MbpsBusStillGetsItsHealthReadsAndNothingFaults) {
  // Given 2 kHz at 4 Mbps: by wire time the state read, two turnarounds and a health read do
  // not fit in 0.5 ms (here the emulated port answers at once, so a health read finds room
  // after the goal write; against the paced emulator a read gives way to it every 50 ms,
  // which bench/controller_loop counts)
  ArmConfig fast = config_;
  fast.bus.baud_rate = 4000000;
  fast.controller.rate = 2000;
  BusMaster bus(port_, fast);
  ControlCore core(fast, bus);
  core.configure();
  Command on;
  on.kind = Command::Kind::kTorqueOn;
  CommandResult r;
  const auto cycle = [&] {
    t_ += core.period();
    port_.set_time(t_);
    hil_.advance(t_);
    core.client_seen(at(t_), true);
    core.cycle(at(t_));
  };
  if (!core.command(on, nullptr, at(t_), r)) {
    for (int i = 0; i < 100 && !core.pop_result(r); ++i) cycle();
  }
  ASSERT_EQ(r.code, CommandResult::Code::kOk);
  // When it runs for 2 s
  for (int i = 0; i < 4000; ++i) cycle();
  // Then every servo's voltage and temperature were read, ten reads a second, and nothing
  // faulted
  EXPECT_GE(core.extra_done(), 19U);
  EXPECT_LE(core.reads_given_way(), 2U) << "only where the period truly had no room";
  for (std::size_t i = 0; i < core.state().servos; ++i) {
    EXPECT_GT(core.state().voltage[i], 0) << "servo " << int(core.state().servo_id[i]);
    EXPECT_GT(core.state().temperature[i], 0) << "servo " << int(core.state().servo_id[i]);
  }
  EXPECT_EQ(core.state().lifecycle, Lifecycle::kActive);
  EXPECT_EQ(core.consecutive_failures(), 0);
}

TEST(BusLimits, TheLoopRateLimitFollowsTheWireTimeOfACycle) {
  ArmConfig config = load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  config.bus.return_delay_time = 0;
  // Given 7 servos at 1 Mbps: a Fast Sync Read of 10 bytes from the 6 that drive a joint and
  // the Sync Writes of goals
  const double at_1m = max_loop_rate(config);
  EXPECT_GT(at_1m, 500.0);
  EXPECT_LT(at_1m, 600.0);
  EXPECT_EQ(rate_limit_error(config, 500, "--rate"), "");
  const std::string refused = rate_limit_error(config, 1000, "--rate");
  EXPECT_NE(refused.find("--rate 1000 Hz is above what the bus carries: at 1000000 bit/s"),
            std::string::npos)
      << refused;
  EXPECT_NE(refused.find("state read of 6 servos"), std::string::npos) << refused;
  // Then four times the baud rate carries four times the rate
  config.bus.baud_rate = 4000000;
  EXPECT_NEAR(max_loop_rate(config), 4 * at_1m, 1e-6 * at_1m);
  EXPECT_EQ(rate_limit_error(config, 2000, "--rate"), "");
  // And a return delay of 250 us (125 x 2 us) costs its time once a cycle
  config.bus.return_delay_time = 125;
  EXPECT_NEAR(1 / max_loop_rate(config), 1 / (4 * at_1m) + 250e-6, 3e-9);  // ns rounding
}

TEST_F(CoreTest, AConfiguredRateAboveTheBusLimitIsRefused) {
  config_.controller.rate = 1000;
  try {
    ControlCore core(config_, bus_);
    FAIL() << "accepted 1000 Hz at 1 Mbps";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.rate 1000 Hz"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace armlab::controller
