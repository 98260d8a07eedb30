// ServoWatch without a bus: replies in, findings and the published health out.
#include "armlab/controller/servo_watch.hpp"

#include <gtest/gtest.h>

#include "armlab/dxl/control_table.hpp"

namespace armlab::controller {
namespace {

using Clock = ServoWatch::Clock;

class ServoWatchTest : public ::testing::Test {
 protected:
  ServoWatchTest() {
    // The RX200: seven servos, the shoulder's shadow (index 2) outside the state read.
    for (std::size_t i = 0; i < config_.servos.size(); ++i) in_read_[i] = i != kShadow;
  }
  static constexpr std::size_t kShadow = 2;
  Clock::time_point at(double s) const {
    return t0_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
  }
  // One state read at `t` [s] that every servo but `silent` answered.
  ServoWatch::Finding read(ServoWatch& w, double t, std::size_t silent = ServoWatch::kNone,
                           std::size_t exempt = ServoWatch::kNone) {
    for (std::size_t i = 0; i < readings_.size(); ++i) readings_[i].fresh = i != silent;
    return w.after_read(std::span<const ServoReading>(readings_.data(), config_.servos.size()),
                        at(t), exempt);
  }
  ArmConfig config_ = load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  ServoWatch::ServoMask in_read_{};
  std::array<ServoReading, kMaxServos> readings_{};
  Clock::time_point t0_ = Clock::time_point{} + std::chrono::seconds(100);
};

TEST_F(ServoWatchTest, AServoThatMissesReadsFaultsAfterEnoughCyclesAndSilence) {
  ServoWatch w(config_, in_read_);
  double t = 0;
  ASSERT_FALSE(read(w, t).fault);
  // Given servo 4 silent from now on, at 200 Hz
  int cycles = 0;
  ServoWatch::Finding f;
  while (!f.fault && cycles < 100) {
    t += 0.005;
    f = read(w, t, 4);
    ++cycles;
  }
  // Then the fault comes once 25 reads were missed and 0.1 s has passed: cycle 25 (0.125 s)
  EXPECT_EQ(cycles, 25) << "cycles to the fault";
  EXPECT_EQ(f.reason, StateSnapshot::FaultReason::kReadFailures);
  EXPECT_EQ(f.servo, 4U);
  EXPECT_EQ(w.consecutive_failures(), 25);
  StateSnapshot s;
  w.publish(s);
  EXPECT_FALSE(s.responding[4]);
  EXPECT_TRUE(s.responding[0]);
  EXPECT_EQ(s.misses[4], 25U);
  EXPECT_NEAR(s.age, 0.125, 1e-9) << "its values are as old as its last answer";
}

TEST_F(ServoWatchTest, ManyMissesInAShortTimeAreNoFault) {
  ServoWatch w(config_, in_read_);
  ASSERT_FALSE(read(w, 0).fault);
  ServoWatch::Finding f;
  for (int i = 1; i <= 40; ++i) f = read(w, i * 0.0005, 1);  // 2 kHz: 20 ms of silence
  EXPECT_FALSE(f.fault) << w.consecutive_failures() << " misses over 20 ms";
  EXPECT_EQ(w.consecutive_failures(), 40);
  // One answer and it is whole again.
  EXPECT_FALSE(read(w, 0.021).fault);
  EXPECT_EQ(w.consecutive_failures(), 0);
}

TEST_F(ServoWatchTest, ARebootingServoIsExpectedToBeSilent) {
  ServoWatch w(config_, in_read_);
  ASSERT_FALSE(read(w, 0).fault);
  ServoWatch::Finding f;
  for (int i = 1; i <= 60; ++i) f = read(w, i * 0.005, 5, 5);
  EXPECT_FALSE(f.fault);
  EXPECT_EQ(w.consecutive_failures(), 0) << "the exempt servo does not count";
  EXPECT_EQ(w.misses(5), 60) << "but its misses are counted";
}

TEST_F(ServoWatchTest, AnAlertIsNewOnceUntilItsBitsAreReadAndClearedWhenTheBitGoes) {
  ServoWatch w(config_, in_read_);
  EXPECT_EQ(w.alerted_servo(), ServoWatch::kNone);
  EXPECT_TRUE(w.note_status(3, dxl::kAlertBit)) << "a new alert";
  EXPECT_FALSE(w.note_status(3, dxl::kAlertBit)) << "the same alert";
  EXPECT_EQ(w.alerted_servo(), 3U);
  EXPECT_EQ(w.erring_servo(), 3U);
  w.hardware_error_read(3, 0x24);
  EXPECT_EQ(w.alerted_servo(), ServoWatch::kNone) << "its bits are known";
  EXPECT_EQ(w.erring_servo(), 3U);
  EXPECT_FALSE(w.note_status(3, dxl::kAlertBit)) << "latched: not new";
  StateSnapshot s;
  w.publish(s);
  EXPECT_EQ(s.hardware_error[3], 0x24);
  EXPECT_FALSE(w.note_status(3, 0)) << "the bit went (a reboot)";
  EXPECT_EQ(w.erring_servo(), ServoWatch::kNone);
  w.publish(s);
  EXPECT_EQ(s.hardware_error[3], 0);
}

TEST_F(ServoWatchTest, HealthReadsFallDueTenTimesASecondAndGoRoundTheServos) {
  ServoWatch w(config_, in_read_);
  EXPECT_EQ(w.health_every(), 20U) << "200 Hz / 10";
  int due_at = 0;
  for (int c = 1; c <= 20 && due_at == 0; ++c) {
    w.tick(false);
    if (w.health_due()) due_at = c;
  }
  EXPECT_EQ(due_at, 20);
  EXPECT_EQ(w.begin_health_read(), 0U);
  EXPECT_FALSE(w.health_due());
  EXPECT_FALSE(w.health_read(0, true, 120, 35, 0, at(0)).fault);
  EXPECT_EQ(w.begin_health_read(), 1U);
  StateSnapshot s;
  w.publish(s);
  EXPECT_EQ(s.voltage[0], 120);
  EXPECT_EQ(s.temperature[0], 35);
  // None fall due in fault.
  for (int c = 0; c < 40; ++c) w.tick(true);
  EXPECT_FALSE(w.health_due());
}

TEST_F(ServoWatchTest, AServoNeverReadIsAskedAgainAtOnce) {
  ServoWatch w(config_, in_read_);
  const std::size_t i = w.begin_health_read();
  EXPECT_FALSE(w.health_read(i, false, 0, 0, 0, at(0)).fault);
  EXPECT_TRUE(w.health_due()) << "a lost first reply is retried the next cycle";
  EXPECT_EQ(w.begin_health_read(), i);
}

TEST_F(ServoWatchTest, AShadowIsWatchedByItsHealthReadsAndFaultsWhenTheyGoUnanswered) {
  ServoWatch w(config_, in_read_);
  w.schedule_health(kShadow);
  ASSERT_EQ(w.begin_health_read(), kShadow);
  ASSERT_FALSE(w.health_read(kShadow, true, 120, 30, 0, at(0)).fault);
  StateSnapshot s;
  w.publish(s);
  EXPECT_TRUE(s.responding[kShadow]);
  // Then it goes silent: each unanswered read is retried the next cycle.
  w.schedule_health(kShadow);
  ServoWatch::Finding f;
  int tries = 0;
  while (!f.fault && tries < 100) {
    ++tries;
    ASSERT_EQ(w.begin_health_read(), kShadow) << "try " << tries;
    f = w.health_read(kShadow, false, 0, 0, 0, at(tries * 0.005));
  }
  EXPECT_EQ(tries, 25);
  EXPECT_EQ(f.reason, StateSnapshot::FaultReason::kNoHealthAnswer);
  EXPECT_EQ(f.servo, kShadow);
  w.publish(s);
  EXPECT_FALSE(s.responding[kShadow]);
  EXPECT_EQ(s.misses[kShadow], 25U);
}

TEST_F(ServoWatchTest, AHealthReplyWithTheAlertBitRaisesTheAlert) {
  ServoWatch w(config_, in_read_);
  const std::size_t i = w.begin_health_read();
  const ServoWatch::Finding f = w.health_read(i, true, 120, 30, dxl::kAlertBit, at(0));
  EXPECT_TRUE(f.alert);
  EXPECT_FALSE(f.fault);
  EXPECT_EQ(w.alerted_servo(), i);
}

}  // namespace
}  // namespace armlab::controller
