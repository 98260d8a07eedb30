// MotionGenerator without a bus: commands and measured positions in, setpoints and events
// out, on a simulated clock.
#include "armlab/controller/motion_generator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

namespace armlab::controller {
namespace {

using Clock = MotionGenerator::Clock;
using State = TrajectoryEvent::State;
using Reason = TrajectoryEvent::Reason;

class MotionGeneratorTest : public ::testing::Test {
 protected:
  MotionGeneratorTest() {
    fresh_.fill(true);
    motion_.hold_at(measured_);
    motion_.client_seen(at(0), true);
  }
  Clock::time_point at(double s) const {
    return t0_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
  }
  // The waist to `waist` [rad] over `time` [s], cubic.
  TrajectoryExecutor& load(double waist, double time, std::uint64_t id = 7) {
    Trajectory& t = executor_->edit();
    t = Trajectory{};
    t.id = id;
    t.joints = config_.arm_joint_count();
    t.active[0] = true;
    t.interpolation = Interpolation::kCubic;
    t.size = 1;
    t.points[0].time = time;
    t.points[0].position[0] = waist;
    executor_->prepare();
    return *executor_;
  }
  // One cycle: the servos track the goal perfectly (measured = last setpoint) unless told.
  Setpoint cycle(bool track = true) {
    t_ += period_;
    if (commander_alive_) motion_.client_seen(at(t_), true);
    if (track) measured_ = motion_.setpoint().position;
    const Setpoint next = motion_.sample(at(t_), measured_, fresh_);
    motion_.accept(next);
    motion_.end_cycle(at(t_));
    return next;
  }
  std::vector<TrajectoryEvent> events() {
    std::vector<TrajectoryEvent> out;
    TrajectoryEvent e;
    while (motion_.pop_event(e)) out.push_back(e);
    return out;
  }

  ArmConfig config_ = load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  JointLimits limits_ = JointLimits::from(config_);
  MotionGenerator motion_{config_, limits_, config_.arm_joint_count()};
  std::unique_ptr<TrajectoryExecutor> executor_ = std::make_unique<TrajectoryExecutor>();
  JointVector measured_{};
  MotionGenerator::Fresh fresh_{};
  double period_ = 0.005;
  double t_ = 0;
  bool commander_alive_ = true;  // the commander is seen every cycle
  Clock::time_point t0_ = Clock::time_point{} + std::chrono::seconds(100);
};

TEST_F(MotionGeneratorTest, ATrajectoryIsSampledToItsGoalAndSucceeds) {
  ASSERT_TRUE(motion_.start(load(0.5, 1.0), at(t_)).ok());
  EXPECT_EQ(motion_.motion(), Motion::kTrajectory);
  EXPECT_EQ(motion_.active_trajectory(), 7U);
  Setpoint mid{};
  for (int i = 0; i < 100; ++i) mid = cycle();  // 0.5 s: half way
  EXPECT_NEAR(mid.position[0], 0.25, 1e-6) << "a cubic from rest to rest is half way at half time";
  EXPECT_GT(mid.velocity[0], 0.5);
  for (int i = 0; i < 110; ++i) cycle();
  EXPECT_EQ(motion_.motion(), Motion::kHold);
  EXPECT_NEAR(motion_.setpoint().position[0], 0.5, 1e-9);
  const auto ev = events();
  ASSERT_EQ(ev.size(), 3U);
  EXPECT_EQ(ev[0].state, State::kAccepted);
  EXPECT_EQ(ev[1].state, State::kExecuting);
  EXPECT_EQ(ev[2].state, State::kSucceeded);
  EXPECT_LT(ev[2].final_error, 0.02);
  EXPECT_EQ(motion_.active_trajectory(), 0U);
}

TEST_F(MotionGeneratorTest, ATrajectoryFarFromTheMeasuredPositionsAbortsOnThePathTolerance) {
  ASSERT_TRUE(motion_.start(load(0.5, 1.0), at(t_)).ok());
  for (int i = 0; i < 40; ++i) cycle();
  // The waist stuck where it is.
  int cycles = 0;
  while (motion_.motion() == Motion::kTrajectory && cycles < 200) {
    cycle(false);
    ++cycles;
  }
  const auto ev = events();
  ASSERT_EQ(ev.size(), 3U);
  EXPECT_EQ(ev[2].state, State::kAborted);
  EXPECT_EQ(ev[2].reason, Reason::kPathTolerance);
  EXPECT_EQ(ev[2].joint, 0U);
  EXPECT_GT(ev[2].max_tracking_error, 0.15);
  EXPECT_EQ(motion_.motion(), Motion::kStopping) << "it brakes from where the setpoint was";
}

TEST_F(MotionGeneratorTest, TheWatchdogStopsAMotionWhoseCommanderWentQuiet) {
  commander_alive_ = false;
  ASSERT_TRUE(motion_.start(load(2.0, 4.0), at(t_)).ok());
  int cycles = 0;
  while (motion_.motion() == Motion::kTrajectory && cycles < 1000) {
    cycle();
    ++cycles;
  }
  // The commander was last seen at 0 s: the stop comes on the first cycle past 0.5 s.
  EXPECT_NEAR(cycles, 101, 1) << "cycles to the watchdog";
  const auto ev = events();
  ASSERT_EQ(ev.size(), 3U);
  EXPECT_EQ(ev[2].reason, Reason::kWatchdog);
  // Then it brakes to rest within the acceleration limit, and holds.
  double v_before = motion_.setpoint().velocity[0];
  int braking = 0;
  while (motion_.motion() == Motion::kStopping && braking < 1000) {
    const Setpoint s = cycle();
    EXPECT_LE(std::abs(s.velocity[0] - v_before), limits_.acceleration[0] * period_ + 1e-9);
    v_before = s.velocity[0];
    ++braking;
  }
  EXPECT_EQ(motion_.motion(), Motion::kHold);
  EXPECT_DOUBLE_EQ(motion_.setpoint().velocity[0], 0.0);
}

TEST_F(MotionGeneratorTest, ACommanderThatLeftStopsTheMotionAtOnce) {
  ASSERT_TRUE(motion_.start(load(0.5, 1.0), at(t_)).ok());
  for (int i = 0; i < 50; ++i) cycle();
  commander_alive_ = false;
  motion_.client_seen(at(t_), false);
  cycle();
  EXPECT_EQ(motion_.motion(), Motion::kStopping);
  const auto ev = events();
  ASSERT_EQ(ev.size(), 3U);
  EXPECT_EQ(ev[2].reason, Reason::kWatchdog);
}

TEST_F(MotionGeneratorTest, HoldAndStopPreemptAndAReplacementIsPreempted) {
  ASSERT_TRUE(motion_.start(load(0.5, 1.0, 1), at(t_)).ok());
  for (int i = 0; i < 20; ++i) cycle();
  auto second = std::make_unique<TrajectoryExecutor>();
  Trajectory t = executor_->trajectory();
  t.id = 2;
  second->load(t);
  ASSERT_TRUE(motion_.start(*second, at(t_)).ok());
  auto ev = events();
  ASSERT_EQ(ev.size(), 5U);
  EXPECT_EQ(ev[2].id, 1U);
  EXPECT_EQ(ev[2].state, State::kPreempted);
  EXPECT_EQ(ev[2].reason, Reason::kReplaced);
  for (int i = 0; i < 20; ++i) cycle();
  motion_.stop(at(t_));
  EXPECT_EQ(motion_.motion(), Motion::kStopping);
  ev = events();
  ASSERT_EQ(ev.size(), 1U);
  EXPECT_EQ(ev[0].reason, Reason::kStopped);
  motion_.hold();
  EXPECT_EQ(motion_.motion(), Motion::kHold);
  EXPECT_TRUE(events().empty()) << "nothing left to preempt";
}

TEST_F(MotionGeneratorTest, AHardwareErrorAbortsAndItsEventWaitsForTheBits) {
  ASSERT_TRUE(motion_.start(load(0.5, 1.0), at(t_)).ok());
  for (int i = 0; i < 20; ++i) cycle();
  (void)events();
  motion_.hardware_error(4, at(t_));
  EXPECT_EQ(motion_.motion(), Motion::kStopping);
  for (int i = 0; i < 3; ++i) cycle();
  EXPECT_TRUE(events().empty()) << "the abort waits for the error bits";
  motion_.hardware_bits(5, 0x04);
  EXPECT_TRUE(events().empty()) << "another servo's bits";
  motion_.hardware_bits(4, 0x04);
  const auto ev = events();
  ASSERT_EQ(ev.size(), 1U);
  EXPECT_EQ(ev[0].reason, Reason::kHardwareError);
  EXPECT_EQ(ev[0].servo_id, 4);
  EXPECT_EQ(ev[0].hardware_bits, 0x04);
}

TEST_F(MotionGeneratorTest, AHardwareErrorsEventGoesWithoutTheBitsWhenTheyCannotBeRead) {
  ASSERT_TRUE(motion_.start(load(0.5, 1.0), at(t_)).ok());
  cycle();
  (void)events();
  motion_.hardware_error(4, at(t_));
  int cycles = 0;
  std::vector<TrajectoryEvent> ev;
  while (ev.empty() && cycles < 500) {
    cycle();
    ++cycles;
    ev = events();
  }
  EXPECT_EQ(cycles, MotionGenerator::kHardwareEventWait + 1);
  ASSERT_EQ(ev.size(), 1U);
  EXPECT_EQ(ev[0].hardware_bits, 0);
}

TEST_F(MotionGeneratorTest, HoldAtClampsTheMeasuredPositionIntoTheLimits) {
  JointVector measured{};
  measured[2] = limits_.upper[2] + 0.2;
  measured[1] = 0.3;
  motion_.hold_at(measured);
  EXPECT_DOUBLE_EQ(motion_.setpoint().position[2], limits_.upper[2]);
  EXPECT_DOUBLE_EQ(motion_.setpoint().position[1], 0.3);
  const Setpoint s = cycle(false);
  EXPECT_DOUBLE_EQ(s.position[1], 0.3) << "held";
  EXPECT_DOUBLE_EQ(s.velocity[1], 0.0);
}

}  // namespace
}  // namespace armlab::controller
