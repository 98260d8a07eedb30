// The servo drive alone (no MuJoCo): the firmware's position loop, PWM and the DC motor line.
#include "armlab/hil/servo_drive.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "armlab/common/arm_config.hpp"

namespace armlab::hil::physics {
namespace {

MotorModel xm430() {
  return {"XM430-W350", 353.5, 4.1, 2.3, 46 * 2 * kPi / 60, 1.5};
}
MotorModel xl430() {
  return {"XL430-W250", 258.5, 1.5, 1.4, 61 * 2 * kPi / 60, 1.5};
}

// A horn with inertia J [kg m^2] under a constant load torque, driven toward `goal` for
// `seconds` at 1 ms steps (semi-implicit Euler). Returns the final angle [rad].
double hold_against_load(ServoDrive& drive, double load, double goal, double seconds) {
  constexpr double kInertia = 0.01, kDt = 0.001;
  double angle = 0, velocity = 0;
  for (int s = 0; s < static_cast<int>(seconds / kDt); ++s) {
    const double tau = drive.step_position(goal, angle, velocity, kDt);
    velocity += (tau - load) / kInertia * kDt;
    angle += velocity * kDt;
  }
  return angle;
}

TEST(ServoDrive, ProportionalGainLeavesTheErrorTheLoadNeeds) {
  // Given P-only gains (D for damping only) holding against a 0.6 N m load.
  ServoDrive drive(xm430(), {800, 0, 2000});
  const double load = 0.6;
  // When it settles,
  const double angle = hold_against_load(drive, load, 0.0, 5.0);
  // then the error is load / (stall torque * KPP / full PWM) pulses.
  const double expected_pulses = load * kFullPwm / (4.1 * 800.0 / 128.0);
  const double error_pulses = -angle / kRadPerCount;
  EXPECT_NEAR(error_pulses, expected_pulses, 0.01 * expected_pulses)
      << "steady error " << error_pulses << " pulses, expected " << expected_pulses;
  EXPECT_NEAR(drive.torque(), load, 1e-3) << "torque " << drive.torque();
  EXPECT_NEAR(drive.pwm(), 800.0 / 128.0 * error_pulses, 0.5) << "pwm " << drive.pwm();
}

TEST(ServoDrive, IntegralGainRemovesTheSteadyError) {
  ServoDrive drive(xm430(), {800, 400, 2000});
  const double angle = hold_against_load(drive, 0.6, 0.0, 20.0);
  EXPECT_LT(std::abs(angle / kRadPerCount), 1.0) << "error " << angle / kRadPerCount << " pulses";
}

TEST(ServoDrive, StalledMotorDrawsStallCurrent) {
  // Full PWM with the horn held still: stall torque and stall current.
  ServoDrive pwm(xm430(), {});
  pwm.step_pwm(kFullPwm, 0.0, 0.001);
  EXPECT_NEAR(pwm.torque(), 4.1, 1e-9) << "torque " << pwm.torque();
  EXPECT_NEAR(pwm.current(), 2.3, 1e-9) << "current " << pwm.current();
  // Position mode far from its goal saturates at PWM Limit: the same stall.
  ServoDrive position(xm430(), {800, 0, 0});
  position.step_position(1.0, 0.0, 0.0, 0.001);
  EXPECT_DOUBLE_EQ(position.pwm(), kFullPwm);
  EXPECT_NEAR(position.current(), 2.3, 1e-9) << "current " << position.current();
  // The XL430 reports load: 1000 per mille at stall, and -1000 the other way.
  ServoDrive xl(xl430(), {640, 0, 4000});
  xl.step_position(-1.0, 0.0, 0.0, 0.001);
  EXPECT_NEAR(xl.load_permille(), -1000, 1e-9) << "load " << xl.load_permille();
  EXPECT_NEAR(xl.current(), -1.4, 1e-9) << "current " << xl.current();
}

TEST(ServoDrive, TorqueFollowsTheMotorLine) {
  const MotorModel m = xl430();
  // At no-load speed full PWM gives nothing; half way, half the stall torque.
  EXPECT_NEAR(motor_torque(m, 1.0, m.no_load_speed), 0.0, 1e-12);
  EXPECT_NEAR(motor_torque(m, 1.0, m.no_load_speed / 2), 0.75, 1e-12);
  // Reversed: the same line mirrored.
  EXPECT_NEAR(motor_torque(m, -1.0, -m.no_load_speed / 2), -0.75, 1e-12);
  // Backdriven against the PWM it brakes harder than stall; at u = 0 it brakes viscously.
  EXPECT_NEAR(motor_torque(m, 0.5, -m.no_load_speed / 2), 1.5, 1e-12);
  EXPECT_NEAR(motor_torque(m, 0.0, 1.0), -1.5 / m.no_load_speed, 1e-12);
  // PWM Limit caps what the loop can ask for.
  ServoDrive limited(m, {640, 0, 0}, 442.5);
  limited.step_position(1.0, 0.0, 0.0, 0.001);
  EXPECT_DOUBLE_EQ(limited.pwm(), 442.5);
  EXPECT_NEAR(limited.torque(), 0.75, 1e-9) << "torque " << limited.torque();
}

TEST(ServoDrive, OverloadTripsAfterSustainedSaturation) {
  ServoDrive drive(xl430(), {640, 0, 4000});
  constexpr double kDt = 0.001;
  // Saturated for 1 s, then a break: the timer starts again.
  for (int s = 0; s < 1000; ++s) drive.step_position(1.0, 0.0, 0.0, kDt);
  EXPECT_FALSE(drive.overloaded()) << "saturated for " << drive.saturated_for() << " s";
  // (The goal's jump kicks the D term for a tick; then the output is off its limit.)
  for (int s = 0; s < 10; ++s) drive.step_position(0.0, 0.0, 0.0, kDt);
  EXPECT_DOUBLE_EQ(drive.saturated_for(), 0.0);
  // Held saturated: it trips at overload_time, and then gives no torque.
  double tripped_at = -1;
  for (int s = 1; s <= 3000 && tripped_at < 0; ++s) {
    drive.step_position(1.0, 0.0, 0.0, kDt);
    if (drive.overloaded()) tripped_at = s * kDt;
  }
  EXPECT_NEAR(tripped_at, 1.5, 1.5 * kDt) << "tripped after " << tripped_at << " s";
  EXPECT_DOUBLE_EQ(drive.torque(), 0.0);
  drive.release();
  drive.step_position(0.1, 0.0, 0.0, kDt);
  EXPECT_TRUE(drive.overloaded()) << "torque off alone does not clear the trip";
  drive.reset();
  drive.step_position(0.1, 0.0, 0.0, kDt);
  EXPECT_FALSE(drive.overloaded());
  EXPECT_GT(drive.torque(), 0.0) << "torque " << drive.torque();
}

}  // namespace
}  // namespace armlab::hil::physics
