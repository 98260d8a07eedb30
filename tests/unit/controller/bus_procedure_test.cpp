// BusProcedures without a bus: the test plays the bus, answering each exchange asked for.
#include "armlab/controller/bus_procedure.hpp"

#include <gtest/gtest.h>

#include "armlab/dxl/control_table.hpp"

namespace armlab::controller {
namespace {

using Clock = BusProcedures::Clock;
using Kind = BusProcedures::Exchange::Kind;
using Code = CommandResult::Code;
using Why = CommandResult::Why;

class BusProceduresTest : public ::testing::Test {
 protected:
  BusProceduresTest() { request_.sequence = 41; }
  static constexpr std::size_t kShadow = 2;
  // The RX200: seven servos, the shoulder's shadow (index 2) outside the state read.
  static BusProcedures::ServoMask rx200() {
    BusProcedures::ServoMask in{};
    for (std::size_t i = 0; i < 7; ++i) in[i] = i != kShadow;
    return in;
  }
  Clock::time_point at(double s) const {
    return t0_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
  }
  CommandResult result() {
    CommandResult r;
    EXPECT_TRUE(p_.pop_result(r)) << "a result";
    return r;
  }
  BusProcedures p_{rx200()};
  CommandResult request_{};
  Lifecycle lifecycle_ = Lifecycle::kTorqueOff;
  Clock::time_point t0_ = Clock::time_point{} + std::chrono::seconds(100);
};

TEST_F(BusProceduresTest, TorqueOnWaitsForGoalsThenOneSyncWriteMakesTheArmActive) {
  p_.torque(true, request_);
  EXPECT_TRUE(p_.busy());
  EXPECT_TRUE(p_.wants_exchange());
  EXPECT_TRUE(p_.torque_coming());
  EXPECT_TRUE(p_.goals_must_go());
  EXPECT_EQ(p_.next(false).kind, Kind::kNone) << "the goals first";
  const BusProcedures::Exchange x = p_.next(true);
  ASSERT_EQ(x.kind, Kind::kTorque);
  EXPECT_TRUE(x.enable);
  EXPECT_EQ(p_.done(true, at(0), lifecycle_), BusProcedures::Outcome::kNothing);
  EXPECT_EQ(lifecycle_, Lifecycle::kActive);
  EXPECT_TRUE(p_.torque_on());
  EXPECT_FALSE(p_.busy());
  const CommandResult r = result();
  EXPECT_EQ(r.sequence, 41U);
  EXPECT_EQ(r.code, Code::kOk);
  EXPECT_EQ(r.lifecycle, Lifecycle::kActive);
}

TEST_F(BusProceduresTest, TorqueOffNeedsNoGoalsAndAnUnansweredWriteIsABusError) {
  p_.torque(false, request_);
  EXPECT_FALSE(p_.goals_must_go());
  ASSERT_EQ(p_.next(false).kind, Kind::kTorque);
  (void)p_.done(false, at(0), lifecycle_);
  const CommandResult r = result();
  EXPECT_EQ(r.code, Code::kBusError);
  EXPECT_EQ(r.why, Why::kNoAnswer);
  EXPECT_EQ(lifecycle_, Lifecycle::kTorqueOff);
}

TEST_F(BusProceduresTest, TorqueInFaultLeavesTheLifecycleInFault) {
  lifecycle_ = Lifecycle::kFault;
  p_.torque(false, request_);
  (void)p_.done(true, at(0), lifecycle_);
  EXPECT_EQ(lifecycle_, Lifecycle::kFault);
  EXPECT_EQ(result().lifecycle, Lifecycle::kFault);
}

TEST_F(BusProceduresTest, ARebootWaitsForTheStateReadThenRestoresTheProfileAndTorque) {
  lifecycle_ = Lifecycle::kActive;
  p_.reboot(4, 5, true, request_);
  ASSERT_EQ(p_.next(true).kind, Kind::kReboot);
  EXPECT_EQ(p_.next(true).servo, 4U);
  (void)p_.done(true, at(0), lifecycle_);
  EXPECT_EQ(p_.step(), BusProcedures::Step::kRebootWait);
  EXPECT_EQ(p_.rebooting(), 5);
  EXPECT_EQ(p_.silent_servo(), 4U);
  EXPECT_FALSE(p_.wants_exchange()) << "the state read tells when it is back";
  p_.after_read(false, at(1.0), lifecycle_);
  EXPECT_EQ(p_.step(), BusProcedures::Step::kRebootWait);
  p_.after_read(true, at(1.5), lifecycle_);
  ASSERT_EQ(p_.step(), BusProcedures::Step::kRestoreProfile);
  // Profile Acceleration, then Profile Velocity, 0 each, 4 bytes.
  BusProcedures::Exchange x = p_.next(true);
  EXPECT_EQ(x.kind, Kind::kWriteRegister);
  EXPECT_EQ(x.address, dxl::reg::kProfileAcceleration);
  EXPECT_EQ(x.value, 0);
  EXPECT_EQ(x.size, 4U);
  EXPECT_EQ(p_.done(true, at(1.505), lifecycle_), BusProcedures::Outcome::kNothing);
  EXPECT_EQ(p_.next(true).address, dxl::reg::kProfileVelocity);
  // Then the core must hold and write the goal before Torque Enable.
  EXPECT_EQ(p_.done(true, at(1.51), lifecycle_), BusProcedures::Outcome::kHoldAndRewriteGoals);
  EXPECT_TRUE(p_.goals_must_go());
  EXPECT_EQ(p_.next(false).kind, Kind::kNone);
  x = p_.next(true);
  EXPECT_EQ(x.address, dxl::reg::kTorqueEnable);
  EXPECT_EQ(x.value, 1);
  EXPECT_EQ(x.size, 1U);
  (void)p_.done(true, at(1.515), lifecycle_);
  const CommandResult r = result();
  EXPECT_EQ(r.code, Code::kOk);
  EXPECT_EQ(r.servo_id, 5);
  EXPECT_EQ(p_.rebooting(), 0);
  EXPECT_FALSE(p_.busy());
}

TEST_F(BusProceduresTest, AShadowIsAskedWhetherItIsBackByHealthReads) {
  p_.reboot(kShadow, 3, false, request_);
  (void)p_.done(true, at(0), lifecycle_);
  EXPECT_TRUE(p_.wants_exchange());
  ASSERT_EQ(p_.next(true).kind, Kind::kHealthRead);
  (void)p_.done(false, at(0.5), lifecycle_);
  EXPECT_EQ(p_.step(), BusProcedures::Step::kRebootWait);
  (void)p_.done(true, at(0.6), lifecycle_);
  EXPECT_EQ(p_.step(), BusProcedures::Step::kRestoreProfile);
  (void)p_.done(true, at(0.605), lifecycle_);
  (void)p_.done(true, at(0.61), lifecycle_);
  EXPECT_EQ(result().code, Code::kOk) << "torque was off: done after the profile";
}

TEST_F(BusProceduresTest, AServoThatDoesNotComeBackInTimeEndsTheReboot) {
  p_.reboot(4, 5, false, request_);
  (void)p_.done(true, at(0), lifecycle_);
  p_.after_read(false, at(2.9), lifecycle_);
  EXPECT_TRUE(p_.busy());
  p_.after_read(false, at(3.01), lifecycle_);
  const CommandResult r = result();
  EXPECT_EQ(r.code, Code::kBusError);
  EXPECT_EQ(r.why, Why::kRebootNotBack);
  EXPECT_EQ(p_.rebooting(), 0);
}

TEST_F(BusProceduresTest, AFailingStepIsTriedFiveTimes) {
  p_.reboot(4, 5, false, request_);
  for (int i = 0; i < BusProcedures::kTries - 1; ++i) {
    (void)p_.done(false, at(0), lifecycle_);
    EXPECT_TRUE(p_.busy()) << "try " << i + 1;
  }
  (void)p_.done(false, at(0), lifecycle_);
  EXPECT_EQ(result().why, Why::kRebootNoAnswer);
  // A restore write that keeps failing names its register.
  p_.reboot(4, 5, false, request_);
  (void)p_.done(true, at(0), lifecycle_);
  p_.after_read(true, at(0.1), lifecycle_);
  (void)p_.done(true, at(0.105), lifecycle_);
  for (int i = 0; i < BusProcedures::kTries; ++i) (void)p_.done(false, at(0.11), lifecycle_);
  const CommandResult r = result();
  EXPECT_EQ(r.why, Why::kRestoreFailed);
  EXPECT_EQ(r.address, dxl::reg::kProfileVelocity);
}

TEST_F(BusProceduresTest, AnInterruptEndsTheProcedureInProgress) {
  p_.interrupt(lifecycle_);
  CommandResult r;
  EXPECT_FALSE(p_.pop_result(r)) << "nothing in progress: no result";
  p_.torque(true, request_);
  p_.interrupt(lifecycle_);
  r = result();
  EXPECT_EQ(r.code, Code::kNotAllowed);
  EXPECT_EQ(r.why, Why::kInterrupted);
  EXPECT_FALSE(p_.busy());
}

}  // namespace
}  // namespace armlab::controller
