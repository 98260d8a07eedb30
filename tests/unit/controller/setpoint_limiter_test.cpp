// SetpointLimiter without a bus: a setpoint in, a safe one and its goal counts out.
#include "armlab/controller/setpoint_limiter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace armlab::controller {
namespace {

class SetpointLimiterTest : public ::testing::Test {
 protected:
  ArmConfig config_ = load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  JointLimits limits_ = JointLimits::from(config_);
  std::size_t joints_ = config_.arm_joint_count();
  double period_ = 0.005;  // [s]
  SetpointLimiter limiter_{config_, limits_, joints_, period_};
  SetpointLimiter::Goals goals_{};
  using Clock = SetpointLimiter::Clock;
};

TEST_F(SetpointLimiterTest, AStepWithinTheLimitsPassesUnchanged) {
  Setpoint previous{};
  Setpoint next{};
  next.position[2] = 0.01;  // 2 rad/s over 5 ms: within 3.14 rad/s
  ASSERT_TRUE(limiter_.limit(previous, next, period_, goals_));
  EXPECT_DOUBLE_EQ(next.position[2], 0.01);
  EXPECT_EQ(goals_[2], limiter_.goal_counts(2, 0.01));
  EXPECT_EQ(goals_[0], 2048) << "0 rad is the middle of the range";
}

TEST_F(SetpointLimiterTest, AStepIsLimitedToTheVelocityLimitOverTheInterval) {
  Setpoint previous{};
  previous.position[0] = 0.5;
  Setpoint next = previous;
  next.position[0] = 1.5;   // 1 rad in one cycle
  next.position[1] = -0.2;  // and back on another joint
  ASSERT_TRUE(limiter_.limit(previous, next, period_, goals_));
  const double step = limits_.velocity[0] * period_;
  EXPECT_NEAR(next.position[0], 0.5 + step, 1e-12) << "step " << next.position[0] - 0.5;
  EXPECT_NEAR(next.position[1], -limits_.velocity[1] * period_, 1e-12);
}

TEST_F(SetpointLimiterTest, APositionBeyondALimitIsClampedToIt) {
  Setpoint previous{};
  previous.position[2] = limits_.upper[2] - 0.001;
  Setpoint next = previous;
  next.position[2] = limits_.upper[2] + 0.004;
  ASSERT_TRUE(limiter_.limit(previous, next, period_, goals_));
  EXPECT_DOUBLE_EQ(next.position[2], limits_.upper[2]);
}

TEST_F(SetpointLimiterTest, ANonFiniteSetpointBecomesThePreviousAtRest) {
  Setpoint previous{};
  previous.position[3] = 0.7;
  previous.velocity[3] = 0.4;
  Setpoint next = previous;
  next.acceleration[1] = std::numeric_limits<double>::quiet_NaN();
  next.position[3] = 0.71;
  EXPECT_FALSE(limiter_.limit(previous, next, period_, goals_));
  EXPECT_DOUBLE_EQ(next.position[3], 0.7);
  EXPECT_DOUBLE_EQ(next.velocity[3], 0.0);
  EXPECT_DOUBLE_EQ(next.acceleration[1], 0.0);
}

TEST_F(SetpointLimiterTest,
       TheIntervalIsThePeriodFirstThenTheTimeSinceTheLastCycleAtMostTwoPeriods) {
  const Clock::time_point t0 = Clock::time_point{} + std::chrono::seconds(10);
  EXPECT_DOUBLE_EQ(limiter_.interval(t0, Clock::time_point{}), period_);
  EXPECT_NEAR(limiter_.interval(t0 + std::chrono::milliseconds(3), t0), 0.003, 1e-12);
  EXPECT_DOUBLE_EQ(limiter_.interval(t0 + std::chrono::milliseconds(50), t0), 2 * period_);
  EXPECT_DOUBLE_EQ(limiter_.interval(t0, t0 + std::chrono::milliseconds(1)), 0.0);
}

TEST_F(SetpointLimiterTest, GoalCountsStayInTheServosRange) {
  // Counts are clamped to 0..4095 whatever the joint's offset does.
  EXPECT_EQ(limiter_.goal_counts(0, 10.0), 4095);
  EXPECT_EQ(limiter_.goal_counts(0, -10.0), 0);
  EXPECT_EQ(limiter_.goal_counts(0, config_.joints[0].to_radians(3000)), 3000);
}

}  // namespace
}  // namespace armlab::controller
