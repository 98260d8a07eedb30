// GripperLoop without a bus: commands in, Goal PWM out.
#include "armlab/controller/gripper_loop.hpp"

#include <gtest/gtest.h>

namespace armlab::controller {
namespace {

TEST(GripperLoop, IdleDrivesNothing) {
  const GripperLoop g(300, 0.35);
  EXPECT_EQ(g.mode(), GripperLoop::Mode::kIdle);
  EXPECT_EQ(g.pwm(0.4), 0);
}

TEST(GripperLoop, OpenAndClosePushAtTheEffortInTheOpeningDirection) {
  // Given a gripper that opens with positive PWM
  GripperLoop g(300, 0.35);
  // When it opens at effort 0.5, then closes at the default effort
  g.command(GripperLoop::Mode::kOpen, 0.5, 0.0);
  const std::int16_t open = g.pwm(0.0);
  g.command(GripperLoop::Mode::kClose, 0.0, 0.0);
  const std::int16_t close = g.pwm(0.0);
  // Then open is +0.5 of full PWM and close -0.35 of it, whatever the position
  EXPECT_EQ(open, 443) << "0.5 * 885 rounded";
  EXPECT_EQ(close, -310) << "0.35 * 885 rounded";
  EXPECT_EQ(g.pwm(-0.9), close);
}

TEST(GripperLoop, AReversedGripperOpensWithNegativePwm) {
  GripperLoop g(-300, 0.35);
  g.command(GripperLoop::Mode::kOpen, 1.0, 0.0);
  EXPECT_EQ(g.pwm(0.0), -885);
}

TEST(GripperLoop, EffortAboveOneIsOne) {
  GripperLoop g(300, 0.35);
  g.command(GripperLoop::Mode::kOpen, 7.0, 0.0);
  EXPECT_DOUBLE_EQ(g.effort(), 1.0);
  EXPECT_EQ(g.pwm(0.0), 885);
}

TEST(GripperLoop, APositionIsHeldByAProportionalLoopCappedAtTheEffort) {
  GripperLoop g(300, 0.35);
  g.command(GripperLoop::Mode::kPosition, 1.0, 0.2);
  // 0.05 rad short: 4 /rad * 0.05 rad * 885 = 177 toward opening
  EXPECT_EQ(g.pwm(0.15), 177);
  // 0.05 rad past it: the same back
  EXPECT_EQ(g.pwm(0.25), -177);
  // At the target: nothing
  EXPECT_EQ(g.pwm(0.2), 0);
  // Far off: capped at the effort
  g.command(GripperLoop::Mode::kPosition, 0.2, 0.8);
  EXPECT_EQ(g.pwm(-0.8), 177) << "0.2 * 885";
  EXPECT_DOUBLE_EQ(g.target(), 0.8);
}

TEST(GripperLoop, IdleKeepsTheTarget) {
  GripperLoop g(300, 0.35);
  g.command(GripperLoop::Mode::kPosition, 0.5, 0.3);
  g.idle();
  EXPECT_EQ(g.pwm(0.0), 0);
  EXPECT_DOUBLE_EQ(g.target(), 0.3);
}

}  // namespace
}  // namespace armlab::controller
