// The servo-bus emulator in-process, clocked by the test: firmware rules and profiles.
#include <gtest/gtest.h>

#include <cmath>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/error.hpp"
#include "armlab/dxl/packet.hpp"
#include "armlab/dxl/parser.hpp"
#include "armlab/hil/bus.hpp"

namespace armlab::hil {
namespace {

namespace reg = dxl::reg;
using dxl::StatusError;

struct Reply {
  std::uint8_t id;
  std::uint8_t error;
  std::vector<std::uint8_t> params;
  std::vector<std::uint8_t> raw;
  double start;
};

class BusTest : public ::testing::Test {
 protected:
  explicit BusTest(BusOptions options = {})
      : config_(load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml")),
        bus_(config_, options) {}

  // Sends an instruction at the current time and returns the parsed replies.
  std::vector<Reply> send(std::size_t n) {
    std::vector<Transmission> out;
    bus_.receive(std::span<const std::uint8_t>(pkt_.data(), n), now_, out);
    std::vector<Reply> replies;
    dxl::StreamParser parser;
    for (const Transmission& t : out) {
      parser.feed(t.bytes, [&](const dxl::Packet& p) {
        replies.push_back({p.id,
                           p.error,
                           {p.params.begin(), p.params.end()},
                           {p.raw.begin(), p.raw.end()},
                           t.start});
      });
    }
    return replies;
  }
  StatusError write(std::uint8_t id, std::uint16_t address, std::int64_t value, std::size_t size) {
    std::array<std::uint8_t, 4> data{};
    dxl::put_value(data, value, size);
    const auto r = send(dxl::encode_write(
        id, address, std::span<const std::uint8_t>(data.data(), size), pkt_.storage()));
    EXPECT_EQ(r.size(), 1U) << "write to " << int{id} << " @" << address;
    return r.empty() ? StatusError::kResultFail : dxl::decode_status_error(r[0].error).error;
  }
  std::int64_t read(std::uint8_t id, std::uint16_t address, std::size_t size) {
    const auto r =
        send(dxl::encode_read(id, address, static_cast<std::uint16_t>(size), pkt_.storage()));
    EXPECT_EQ(r.size(), 1U);
    if (r.empty() || r[0].params.size() != size) return -999999;
    return dxl::get_value(r[0].params, size, size > 1);  // 1-byte registers are unsigned
  }
  void run_until(double t) {
    now_ = t;
    bus_.advance(now_);
  }
  // Torque on in position mode, holding where it is.
  void hold(std::uint8_t id) {
    ASSERT_EQ(write(id, reg::kGoalPosition, read(id, reg::kPresentPosition, 4), 4),
              StatusError::kNone);
    ASSERT_EQ(write(id, reg::kTorqueEnable, 1, 1), StatusError::kNone);
  }

  ArmConfig config_;
  ServoBus bus_;
  dxl::PacketBuffer pkt_;
  double now_ = 0;
};

TEST_F(BusTest, BroadcastPingIsAnsweredByEveryServoInIdOrder) {
  const auto r = send(dxl::encode_ping(dxl::kBroadcastId, pkt_.storage()));
  ASSERT_EQ(r.size(), 7U);
  for (std::size_t i = 0; i < r.size(); ++i) EXPECT_EQ(r[i].id, i + 1);
}

TEST_F(BusTest, BroadcastWritesAreNotAnswered) {
  std::array<std::uint8_t, 1> on{1};
  EXPECT_TRUE(send(dxl::encode_write(dxl::kBroadcastId, reg::kLed, on, pkt_.storage())).empty());
  EXPECT_EQ(read(6, reg::kLed, 1), 1) << "the broadcast write took effect";
}

TEST_F(BusTest, StatusReturnLevelLimitsReplies) {
  // The new level already applies to the status of the write that sets it.
  std::array<std::uint8_t, 1> on{1};
  EXPECT_TRUE(send(dxl::encode_write(1, reg::kStatusReturnLevel, on, pkt_.storage())).empty());
  EXPECT_TRUE(send(dxl::encode_write(1, reg::kLed, on, pkt_.storage())).empty())
      << "level 1: writes get no status";
  EXPECT_EQ(read(1, reg::kLed, 1), 1) << "level 1: reads do";
  std::array<std::uint8_t, 1> zero{0};
  EXPECT_TRUE(send(dxl::encode_write(1, reg::kStatusReturnLevel, zero, pkt_.storage())).empty());
  EXPECT_TRUE(send(dxl::encode_read(1, reg::kLed, 1, pkt_.storage())).empty())
      << "level 0: reads get no status";
  EXPECT_EQ(send(dxl::encode_ping(1, pkt_.storage())).size(), 1U) << "ping is always answered";
}

TEST_F(BusTest, WriteRulesGiveTheFirmwareErrorNumbers) {
  EXPECT_EQ(write(1, reg::kGoalPosition, 5000, 4), StatusError::kDataLimit)
      << "beyond Max Position Limit 4095";
  EXPECT_EQ(write(1, reg::kReturnDelayTime, 255, 1), StatusError::kDataRange);
  EXPECT_EQ(write(1, reg::kGoalPosition, 100, 2), StatusError::kDataLength)
      << "half of a 4-byte item";
  EXPECT_EQ(write(1, reg::kModelNumber, 1, 2), StatusError::kAccess) << "read-only";
  EXPECT_EQ(write(1, 14, 0, 1), StatusError::kAccess) << "reserved address";
  EXPECT_EQ(write(1, reg::kOperatingMode, 0, 1), StatusError::kDataRange)
      << "XL430 has no current mode";
  EXPECT_EQ(write(2, reg::kOperatingMode, 0, 1), StatusError::kNone) << "XM430 has";
  EXPECT_EQ(write(7, reg::kGoalPwm, 900, 2), StatusError::kDataRange);
  ASSERT_EQ(write(7, reg::kPwmLimit, 500, 2), StatusError::kNone);
  EXPECT_EQ(write(7, reg::kGoalPwm, 600, 2), StatusError::kDataLimit) << "beyond PWM Limit";
}

TEST_F(BusTest, UnknownInstructionIsAnInstructionError) {
  const std::size_t n = dxl::encode_packet(1, 0x7E, {}, pkt_.storage());
  const auto r = send(n);
  ASSERT_EQ(r.size(), 1U);
  EXPECT_EQ(dxl::decode_status_error(r[0].error).error, StatusError::kInstruction);
}

TEST_F(BusTest, BadCrcIsAnsweredWithCrcError) {
  std::size_t n = dxl::encode_ping(3, pkt_.storage());
  pkt_.storage()[n - 1] ^= 0x01;
  const auto r = send(n);
  ASSERT_EQ(r.size(), 1U);
  EXPECT_EQ(dxl::decode_status_error(r[0].error).error, StatusError::kCrc);
}

TEST_F(BusTest, RegWriteWaitsForAction) {
  std::array<std::uint8_t, 1> on{1};
  ASSERT_EQ(send(dxl::encode_reg_write(5, reg::kLed, on, pkt_.storage())).size(), 1U);
  EXPECT_EQ(read(5, reg::kLed, 1), 0);
  EXPECT_EQ(read(5, reg::kRegisteredInstruction, 1), 1);
  EXPECT_TRUE(send(dxl::encode_action(dxl::kBroadcastId, pkt_.storage())).empty());
  EXPECT_EQ(read(5, reg::kLed, 1), 1);
  EXPECT_EQ(read(5, reg::kRegisteredInstruction, 1), 0);
  const auto r = send(dxl::encode_action(5, pkt_.storage()));
  ASSERT_EQ(r.size(), 1U);
  EXPECT_EQ(dxl::decode_status_error(r[0].error).error, StatusError::kInstruction)
      << "Action with nothing registered";
}

TEST_F(BusTest, RebootRestoresRamAndKeepsEeprom) {
  ASSERT_EQ(write(6, reg::kReturnDelayTime, 20, 1), StatusError::kNone);
  ASSERT_EQ(write(6, reg::kLed, 1, 1), StatusError::kNone);
  ASSERT_EQ(send(dxl::encode_reboot(6, pkt_.storage())).size(), 1U);
  EXPECT_EQ(read(6, reg::kLed, 1), 0);
  EXPECT_EQ(read(6, reg::kReturnDelayTime, 1), 20);
}

TEST_F(BusTest, FactoryResetAllMovesTheServoToId1At57600) {
  // Refused with torque on
  hold(6);
  auto r = send(dxl::encode_factory_reset(6, dxl::FactoryResetMode::kAll, pkt_.storage()));
  ASSERT_EQ(r.size(), 1U);
  EXPECT_EQ(dxl::decode_status_error(r[0].error).error, StatusError::kAccess);
  ASSERT_EQ(write(6, reg::kTorqueEnable, 0, 1), StatusError::kNone);
  // Never on broadcast
  EXPECT_TRUE(send(dxl::encode_factory_reset(dxl::kBroadcastId, dxl::FactoryResetMode::kAll,
                                             pkt_.storage()))
                  .empty());
  // Reset all but ID keeps the servo reachable by ID, loses the baud rate: gone from the bus
  r = send(dxl::encode_factory_reset(6, dxl::FactoryResetMode::kAllButIdAndBaud, pkt_.storage()));
  ASSERT_EQ(r.size(), 1U);
  EXPECT_EQ(r[0].error, 0);
  EXPECT_EQ(read(6, reg::kReturnDelayTime, 1), 250) << "factory default 500 us";
  EXPECT_EQ(read(6, reg::kDriveMode, 1), 0);
  r = send(dxl::encode_factory_reset(6, dxl::FactoryResetMode::kAll, pkt_.storage()));
  ASSERT_EQ(r.size(), 1U);
  EXPECT_TRUE(send(dxl::encode_ping(6, pkt_.storage())).empty());
  EXPECT_EQ(bus_.servos()[5].id(), 1);
  EXPECT_EQ(bus_.servos()[5].baud_rate(), 57600U);
}

TEST_F(BusTest, SyncReadAnswersInTheListedOrderAndSkipsAbsentIds) {
  const std::array<std::uint8_t, 4> ids{4, 9, 1, 7};
  const auto r = send(dxl::encode_sync_read(reg::kModelNumber, 2, ids, pkt_.storage()));
  ASSERT_EQ(r.size(), 3U);
  EXPECT_EQ(r[0].id, 4);
  EXPECT_EQ(r[1].id, 1);
  EXPECT_EQ(r[2].id, 7);
  EXPECT_EQ(dxl::get_u16(r[0].params, 0), dxl::kModelXM430W350);
}

TEST_F(BusTest, BulkReadAndFastBulkReadGiveEachServoItsOwnRange) {
  const std::array<dxl::BulkReadItem, 2> items{{{2, reg::kModelNumber, 2}, {5, reg::kId, 1}}};
  auto r = send(dxl::encode_bulk_read(items, pkt_.storage()));
  ASSERT_EQ(r.size(), 2U);
  EXPECT_EQ(dxl::get_u16(r[0].params, 0), dxl::kModelXM430W350);
  EXPECT_EQ(r[1].params, std::vector<std::uint8_t>{5});
  r = send(dxl::encode_fast_bulk_read(items, pkt_.storage()));
  ASSERT_EQ(r.size(), 1U);
  dxl::Packet p;
  p.id = r[0].id;
  p.instruction = 0x55;
  p.raw = r[0].raw;
  const std::array<std::uint16_t, 2> lengths{2, 1};
  int slots = 0;
  EXPECT_TRUE(dxl::for_each_fast_slot(
      p, lengths,
      [&](std::size_t, std::uint8_t, std::uint8_t, std::span<const std::uint8_t>, bool ok) {
        EXPECT_TRUE(ok);
        ++slots;
      }));
  EXPECT_EQ(slots, 2);
}

TEST_F(BusTest, BulkWriteReachesEachServo) {
  const std::array<std::uint8_t, 1> one{1};
  const std::array<std::uint8_t, 1> two{2};
  const std::array<dxl::BulkWriteItem, 2> items{
      {{1, reg::kLed, one}, {6, reg::kStatusReturnLevel, two}}};
  EXPECT_TRUE(send(dxl::encode_bulk_write(items, pkt_.storage())).empty());
  EXPECT_EQ(read(1, reg::kLed, 1), 1);
  EXPECT_EQ(read(6, reg::kStatusReturnLevel, 1), 2);
}

TEST_F(BusTest, VelocityBasedTrapezoidTakesDistanceOverSpeedPlusSpeedOverAcceleration) {
  // Given the waist in velocity-based profile mode: Profile Velocity 50 (11.45 rpm),
  // Profile Acceleration 20 (4291.5 rev/min^2)
  ASSERT_EQ(write(1, reg::kDriveMode, 0, 1), StatusError::kNone);
  ASSERT_EQ(write(1, reg::kProfileVelocity, 50, 4), StatusError::kNone);
  ASSERT_EQ(write(1, reg::kProfileAcceleration, 20, 4), StatusError::kNone);
  hold(1);
  const double start = static_cast<double>(read(1, reg::kPresentPosition, 4));
  const double distance = 800;  // [pulse]
  ASSERT_EQ(write(1, reg::kGoalPosition, static_cast<std::int64_t>(start + distance), 4),
            StatusError::kNone);
  const double v = 50 * kRadPerSecPerVelocityUnit / kRadPerCount;  // [pulse/s]
  const double a = 20 * kRadPerSec2PerAccelUnit / kRadPerCount;    // [pulse/s^2]
  const double expected = distance / v + v / a;
  // When the emulator runs, note when the profile reaches the goal
  double arrived = -1;
  const double t0 = now_;
  for (double t = t0; t < t0 + 2 * expected; t += 1e-3) {
    run_until(t);
    if (arrived < 0 && (bus_.servos()[0].value(reg::kMovingStatus) & 0x02) == 0) {
      arrived = t - t0;
    }
  }
  // The last half pulse of the deceleration takes sqrt(1 / a) = 14 ms; the profile ends
  // when the trajectory is within it.
  EXPECT_NEAR(arrived, expected, 0.02) << "v " << v << " pulse/s, a " << a << " pulse/s^2";
  EXPECT_NEAR(static_cast<double>(read(1, reg::kPresentPosition, 4)), start + distance, 1.0);
  EXPECT_EQ(read(1, reg::kMovingStatus, 1) & 0x30, 0x30) << "trapezoidal profile";
}

TEST_F(BusTest, TimeBasedProfileArrivesAtTheProfileTime) {
  ASSERT_EQ(write(4, reg::kProfileVelocity, 800, 4), StatusError::kNone);      // [ms] whole move
  ASSERT_EQ(write(4, reg::kProfileAcceleration, 200, 4), StatusError::kNone);  // [ms] each ramp
  hold(4);
  const std::int64_t start = read(4, reg::kPresentPosition, 4);
  ASSERT_EQ(write(4, reg::kGoalPosition, start - 500, 4), StatusError::kNone);
  double arrived = -1;
  const double t0 = now_;
  for (double t = t0; t < t0 + 1.6; t += 1e-3) {
    run_until(t);
    if (arrived < 0 && (bus_.servos()[3].value(reg::kMovingStatus) & 0x02) == 0) arrived = t - t0;
  }
  EXPECT_NEAR(arrived, 0.8, 0.02);
  EXPECT_NEAR(static_cast<double>(read(4, reg::kPresentPosition, 4)),
              static_cast<double>(start - 500), 1.0);
}

TEST_F(BusTest, ZeroProfileVelocityMovesAtTheVelocityLimit) {
  ASSERT_EQ(write(1, reg::kDriveMode, 0, 1), StatusError::kNone);
  ASSERT_EQ(write(1, reg::kProfileVelocity, 0, 4), StatusError::kNone);
  ASSERT_EQ(write(1, reg::kProfileAcceleration, 0, 4), StatusError::kNone);
  hold(1);
  const std::int64_t start = read(1, reg::kPresentPosition, 4);
  ASSERT_EQ(write(1, reg::kGoalPosition, start + 1000, 4), StatusError::kNone);
  run_until(now_ + 0.2);
  // Velocity Limit 131 x 0.229 rpm = 3.14 rad/s = 2000 pulse/s: 400 pulses in 0.2 s.
  const double limit = 131 * kRadPerSecPerVelocityUnit / kRadPerCount;
  EXPECT_NEAR(static_cast<double>(read(1, reg::kPresentPosition, 4) - start), 0.2 * limit,
              0.01 * limit);
  EXPECT_NEAR(static_cast<double>(read(1, reg::kPresentVelocity, 4)), 131.0, 2.0);
}

TEST_F(BusTest, TorqueOffLeavesTheJointWhereItIs) {
  const std::int64_t before = read(2, reg::kPresentPosition, 4);
  run_until(now_ + 1.0);
  EXPECT_EQ(read(2, reg::kPresentPosition, 4), before);
  EXPECT_EQ(read(2, reg::kMoving, 1), 0);
}

TEST_F(BusTest, GripperInPwmModeRunsToItsStopAndStalls) {
  EXPECT_EQ(read(7, reg::kOperatingMode, 1), 16);
  ASSERT_EQ(write(7, reg::kTorqueEnable, 1, 1), StatusError::kNone);
  ASSERT_EQ(write(7, reg::kGoalPwm, -300, 2), StatusError::kNone);
  run_until(now_ + 0.1);
  EXPECT_LT(read(7, reg::kPresentVelocity, 4), -20) << "closing";
  run_until(now_ + 3.0);
  const JointConfig& g = *config_.joint("gripper");
  EXPECT_NEAR(bus_.joints()[5].position, g.lower, 1e-9);
  EXPECT_EQ(read(7, reg::kPresentVelocity, 4), 0);
  EXPECT_LT(read(7, reg::kPresentCurrent, 2), -200) << "stalled against the stop: load";
}

TEST_F(BusTest, ShadowAnswersNothingAddressedToItsSecondaryId) {
  const auto r = send(dxl::encode_read(2, reg::kId, 1, pkt_.storage()));
  ASSERT_EQ(r.size(), 1U);
  EXPECT_EQ(r[0].id, 2);
  EXPECT_EQ(r[0].params, std::vector<std::uint8_t>{2});
}

TEST_F(BusTest, InterByteTimeoutDropsAPartialInstruction) {
  const std::size_t n = dxl::encode_ping(1, pkt_.storage());
  std::vector<Transmission> out;
  bus_.receive(std::span<const std::uint8_t>(pkt_.data(), 5), 0.0, out);
  bus_.receive(std::span<const std::uint8_t>(pkt_.data() + 5, n - 5), 0.010, out);
  EXPECT_TRUE(out.empty()) << "the rest came 10 ms later: the servo had dropped the start";
  EXPECT_EQ(bus_.counters().timeouts, 1U);
}

TEST_F(BusTest, BackDriveRefusesTorqueOnAndOutOfTravel) {
  hold(4);
  EXPECT_THROW(bus_.back_drive("elbow", 0.0, 1.0), Error);
  EXPECT_THROW(bus_.back_drive("waist", 4.0, 1.0), Error);
  EXPECT_NO_THROW(bus_.back_drive("waist", 0.5, 1.0));
  run_until(now_ + 1.0);
  EXPECT_NEAR(bus_.joints()[0].position, 0.5, 1e-9);
}

TEST_F(BusTest, SecondaryIdReachesRamButNotEeprom) {
  // A write to ID 2 of an EEPROM item changes the shoulder only, not its shadow.
  ASSERT_EQ(write(2, reg::kReturnDelayTime, 7, 1), StatusError::kNone);
  EXPECT_EQ(read(2, reg::kReturnDelayTime, 1), 7);
  EXPECT_EQ(read(3, reg::kReturnDelayTime, 1), 0);
  ASSERT_EQ(write(2, reg::kLed, 1, 1), StatusError::kNone);
  EXPECT_EQ(read(3, reg::kLed, 1), 1) << "RAM reaches the shadow";
}

TEST_F(BusTest, TorqueOnWithoutAGoalWriteHoldsWhereTheJointIs) {
  const std::int64_t before = read(4, reg::kPresentPosition, 4);
  EXPECT_EQ(read(4, reg::kGoalPosition, 4), before) << "Goal Position starts at the horn";
  ASSERT_EQ(write(4, reg::kTorqueEnable, 1, 1), StatusError::kNone);
  run_until(now_ + 0.5);
  EXPECT_NEAR(static_cast<double>(read(4, reg::kPresentPosition, 4)), static_cast<double>(before),
              1.0);
}

TEST_F(BusTest, MovingStaysSetWhileASlowProfileRuns) {
  ASSERT_EQ(write(6, reg::kDriveMode, 0, 1), StatusError::kNone);
  ASSERT_EQ(write(6, reg::kProfileVelocity, 1, 4),
            StatusError::kNone);  // 0.229 rpm, below Moving Threshold 10
  hold(6);
  ASSERT_EQ(write(6, reg::kGoalPosition, read(6, reg::kPresentPosition, 4) + 100, 4),
            StatusError::kNone);
  run_until(now_ + 0.2);
  EXPECT_EQ(read(6, reg::kMoving, 1), 1);
  const auto r = send(dxl::encode_clear_multi_turn(6, pkt_.storage()));
  ASSERT_EQ(r.size(), 1U);
  EXPECT_EQ(dxl::decode_status_error(r[0].error).error, StatusError::kResultFail)
      << "Clear only while stopped";
}

TEST_F(BusTest, ControlTableBackupStoresAndRestores) {
  hold(5);
  auto r = send(dxl::encode_control_table_backup(5, true, pkt_.storage()));
  ASSERT_EQ(r.size(), 1U);
  EXPECT_EQ(dxl::decode_status_error(r[0].error).error, StatusError::kResultFail) << "torque on";
  ASSERT_EQ(write(5, reg::kTorqueEnable, 0, 1), StatusError::kNone);
  ASSERT_EQ(write(5, reg::kPositionPGain, 900, 2), StatusError::kNone);
  r = send(dxl::encode_control_table_backup(5, true, pkt_.storage()));
  ASSERT_EQ(r.size(), 1U);
  EXPECT_EQ(r[0].error, 0);
  EXPECT_EQ(read(5, reg::kBackupReady, 1), 1);
  ASSERT_EQ(write(5, reg::kPositionPGain, 100, 2), StatusError::kNone);
  r = send(dxl::encode_control_table_backup(5, false, pkt_.storage()));
  ASSERT_EQ(r.size(), 1U);
  EXPECT_EQ(read(5, reg::kPositionPGain, 2), 900);
}

class PacedBusTest : public BusTest {
 protected:
  PacedBusTest() : BusTest(BusOptions{.pace = true}) {}
};

TEST_F(PacedBusTest, RepliesWaitForTheInstructionWireTimeAndTheReturnDelay) {
  ASSERT_EQ(write(3, reg::kReturnDelayTime, 100, 1), StatusError::kNone);  // 200 us
  now_ = 1.0;
  const std::size_t n = dxl::encode_ping(3, pkt_.storage());
  const auto r = send(n);
  ASSERT_EQ(r.size(), 1U);
  EXPECT_NEAR(r[0].start - 1.0, static_cast<double>(n) * 10e-6 + 200e-6, 1e-9);
  // Sync Read: the second servo waits for the first's reply to finish.
  const std::array<std::uint8_t, 2> ids{1, 2};
  now_ = 2.0;
  const std::size_t m = dxl::encode_sync_read(reg::kId, 1, ids, pkt_.storage());
  const auto s = send(m);
  ASSERT_EQ(s.size(), 2U);
  EXPECT_NEAR(s[0].start - 2.0, static_cast<double>(m) * 10e-6, 1e-9);
  EXPECT_NEAR(s[1].start - s[0].start, static_cast<double>(s[0].raw.size()) * 10e-6, 1e-9);
}

}  // namespace
}  // namespace armlab::hil
