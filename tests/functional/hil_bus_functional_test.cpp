// armlab-hil as a separate process, spoken to in real Protocol 2.0 bytes over its pty.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <thread>

#include "armlab/common/error.hpp"
#include "armlab/dxl/control_table.hpp"
#include "hil.pb.h"
#include "support/hil_fixture.hpp"

namespace armlab::test {
namespace {

using controller::RxResult;
using controller::StatusPacket;
using namespace std::chrono_literals;
namespace reg = dxl::reg;

const hil::v1::ServoState& truth(const hil::v1::BusState& st, std::uint32_t id) {
  for (const auto& s : st.servos()) {
    if (s.id() == id) return s;
  }
  throw std::runtime_error("no servo " + std::to_string(id) + " in ground truth");
}

TEST_F(HilTest, PingsEveryServoAndGetsTheModelTheConfigNames) {
  for (const ServoConfig& sc : config_.servos) {
    StatusPacket s;
    const std::size_t n = dxl::encode_ping(sc.id, pkt_.storage());
    ASSERT_EQ(transact(n, sc.id, s), RxResult::kOk) << "servo " << int{sc.id} << " did not answer";
    EXPECT_EQ(s.error, 0) << "servo " << int{sc.id};
    ASSERT_EQ(s.params().size(), 3U);
    EXPECT_EQ(dxl::get_u16(s.params(), 0), sc.model->model_number)
        << "servo " << int{sc.id} << " (" << sc.name << ") expected " << sc.model->name;
    EXPECT_GE(s.params()[2], 45) << "Fast Sync Read needs firmware 45 or later";
  }
  // Nobody answers an ID that is not on the bus.
  StatusPacket s;
  EXPECT_EQ(transact(dxl::encode_ping(42, pkt_.storage()), 42, s, 20ms), RxResult::kTimeout);
}

TEST_F(HilTest, EepromWriteIsRefusedWithTorqueOnAndAcceptedWithTorqueOff) {
  // Given servo 1 with torque on
  ASSERT_EQ(write(1, reg::kTorqueEnable, 1, 1), 0);
  // When writing Return Delay Time (EEPROM) it answers Access Error and keeps the value
  const int refused = write(1, reg::kReturnDelayTime, 10, 1);
  EXPECT_EQ(refused, static_cast<int>(dxl::StatusError::kAccess))
      << dxl::describe_status_error(static_cast<std::uint8_t>(refused));
  EXPECT_EQ(read(1, reg::kReturnDelayTime, 1), 0);
  // Then with torque off the same write succeeds
  ASSERT_EQ(write(1, reg::kTorqueEnable, 0, 1), 0);
  EXPECT_EQ(write(1, reg::kReturnDelayTime, 10, 1), 0);
  EXPECT_EQ(read(1, reg::kReturnDelayTime, 1), 10);
  // An out-of-range value is a Data Range Error; a read-only register an Access Error.
  EXPECT_EQ(write(1, reg::kReturnDelayTime, 255, 1),
            static_cast<int>(dxl::StatusError::kDataRange));
  EXPECT_EQ(write(1, reg::kPresentPosition, 5, 4), static_cast<int>(dxl::StatusError::kAccess));
}

TEST_F(HilTest, SyncWrittenGoalsAreReachedAtTheProfileSpeed) {
  // Given waist (1) and elbow (4) in time-based profile mode: a 1000 ms move with 250 ms
  // of acceleration at each end.
  const std::array<std::uint8_t, 2> ids{1, 4};
  for (const std::uint8_t id : ids) {
    ASSERT_EQ(write(id, reg::kProfileVelocity, 1000, 4), 0);
    ASSERT_EQ(write(id, reg::kProfileAcceleration, 250, 4), 0);
    const auto present = read(id, reg::kPresentPosition, 4);
    ASSERT_TRUE(present);
    ASSERT_EQ(write(id, reg::kGoalPosition, *present, 4), 0);
    ASSERT_EQ(write(id, reg::kTorqueEnable, 1, 1), 0);
  }
  const std::int64_t start1 = *read(1, reg::kPresentPosition, 4);
  const std::int64_t start4 = *read(4, reg::kPresentPosition, 4);
  const std::int64_t goal1 = start1 + 600;
  const std::int64_t goal4 = 2048;
  // When both goals go out in one Sync Write
  std::array<std::uint8_t, 8> data{};
  dxl::put_value(std::span(data).subspan(0), goal1, 4);
  dxl::put_value(std::span(data).subspan(4), goal4, 4);
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(bus_->send(std::span<const std::uint8_t>(
      pkt_.data(), dxl::encode_sync_write(reg::kGoalPosition, 4, ids, data, pkt_.storage()))));
  // Then halfway through the move they are near halfway, not there yet
  std::this_thread::sleep_until(t0 + 500ms);
  const std::int64_t mid1 = *read(1, reg::kPresentPosition, 4);
  const double frac1 = static_cast<double>(mid1 - start1) / static_cast<double>(goal1 - start1);
  EXPECT_GT(frac1, 0.35) << "waist at " << mid1 << " after 0.5 s (start " << start1 << ", goal "
                         << goal1 << ")";
  EXPECT_LT(frac1, 0.65) << "waist at " << mid1 << " after 0.5 s (start " << start1 << ", goal "
                         << goal1 << ")";
  EXPECT_EQ(read(1, reg::kMoving, 1), 1);
  // And after the profile time they have arrived and stopped
  std::this_thread::sleep_until(t0 + 1150ms);
  EXPECT_NEAR(static_cast<double>(*read(1, reg::kPresentPosition, 4)), static_cast<double>(goal1),
              2.0);
  EXPECT_NEAR(static_cast<double>(*read(4, reg::kPresentPosition, 4)), static_cast<double>(goal4),
              2.0)
      << "elbow started at " << start4;
  EXPECT_EQ(read(1, reg::kMoving, 1), 0);
  EXPECT_EQ(*read(1, reg::kMovingStatus, 1) & 0x01, 0x01) << "in-position bit";
  // The ground truth agrees: the elbow joint is at 0 rad.
  const auto st = control_->state();
  EXPECT_NEAR(truth(st, 4).joint_position(), 0.0, 2 * kRadPerCount);
}

TEST_F(HilTest, FastSyncReadAnswersWithOnePacketAndValidSlotsForAllSeven) {
  std::vector<std::uint8_t> ids;
  for (const ServoConfig& sc : config_.servos) ids.push_back(sc.id);
  // Present Current .. Present Position: addresses 126..135.
  const std::size_t n = dxl::encode_fast_sync_read(reg::kPresentCurrent, 10, ids, pkt_.storage());
  ASSERT_TRUE(bus_->send(std::span<const std::uint8_t>(pkt_.data(), n)));
  StatusPacket s;
  ASSERT_EQ(bus_->receive(s, std::chrono::steady_clock::now() + 50ms), RxResult::kOk);
  EXPECT_EQ(s.id, dxl::kBroadcastId);
  const std::vector<std::uint16_t> lengths(ids.size(), 10);
  std::vector<std::uint8_t> seen;
  std::vector<std::int64_t> positions;
  const bool shaped =
      dxl::for_each_fast_slot(s.view(), lengths,
                              [&](std::size_t, std::uint8_t id, std::uint8_t err,
                                  std::span<const std::uint8_t> d, bool crc_ok) {
                                EXPECT_TRUE(crc_ok) << "slot of servo " << int{id};
                                EXPECT_EQ(err, 0) << "servo " << int{id};
                                seen.push_back(id);
                                positions.push_back(dxl::get_value(d.subspan(6), 4, true));
                              });
  ASSERT_TRUE(shaped) << "reply of " << s.raw.size() << " bytes does not fit 7 slots of 10 bytes";
  EXPECT_EQ(seen, ids);
  // Nothing else follows: one packet for all.
  StatusPacket extra;
  EXPECT_EQ(bus_->receive(extra, std::chrono::steady_clock::now() + 10ms), RxResult::kTimeout);
  const auto st = control_->state();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    EXPECT_EQ(positions[i], truth(st, ids[i]).present_position()) << "servo " << int{ids[i]};
  }
}

TEST_F(HilTest, ShadowFollowsWritesToItsPrimaryAndTurnsTheOtherWay) {
  // Given shoulder (2) and its shadow (3, Secondary ID 2, reverse) with torque on
  for (const std::uint8_t id : {std::uint8_t{2}, std::uint8_t{3}}) {
    ASSERT_EQ(write(id, reg::kProfileVelocity, 300, 4), 0);
    ASSERT_EQ(write(id, reg::kProfileAcceleration, 100, 4), 0);
    ASSERT_EQ(write(id, reg::kGoalPosition, *read(id, reg::kPresentPosition, 4), 4), 0);
    ASSERT_EQ(write(id, reg::kTorqueEnable, 1, 1), 0);
  }
  EXPECT_EQ(read(3, reg::kSecondaryId, 1), 2);
  // When only ID 2 is told to go to 2048 + 300 (one status: the shadow stays quiet); from
  // the sleep pose that is 1473 pulses, longer than 300 ms at the Velocity Limit: 0.74 s.
  ASSERT_EQ(write(2, reg::kGoalPosition, 2348, 4), 0);
  StatusPacket extra;
  EXPECT_EQ(bus_->receive(extra, std::chrono::steady_clock::now() + 10ms), RxResult::kTimeout)
      << "a second status came from id " << int{extra.id};
  std::this_thread::sleep_for(1000ms);
  // Then both report 2348 in their own frames and their horns turn opposite ways
  EXPECT_EQ(read(3, reg::kGoalPosition, 4), 2348);
  EXPECT_NEAR(static_cast<double>(*read(2, reg::kPresentPosition, 4)), 2348.0, 2.0);
  EXPECT_NEAR(static_cast<double>(*read(3, reg::kPresentPosition, 4)), 2348.0, 2.0);
  const auto st = control_->state();
  const double horn2 = truth(st, 2).horn_angle();
  const double horn3 = truth(st, 3).horn_angle();
  EXPECT_NEAR(horn2, 300 * kRadPerCount, 3 * kRadPerCount);
  EXPECT_NEAR(horn3, -horn2, 1e-9)
      << "shadow horn " << horn3 << " rad, primary " << horn2 << " rad";
}

TEST_F(HilTest, SilentServoTimesOutAndTheOthersStillAnswer) {
  control_->set_silent(5, true);
  StatusPacket s;
  EXPECT_EQ(transact(dxl::encode_ping(5, pkt_.storage()), 5, s, 20ms), RxResult::kTimeout);
  EXPECT_EQ(transact(dxl::encode_ping(4, pkt_.storage()), 4, s, 20ms), RxResult::kOk);
  // A Fast Sync Read over all seven cannot come back whole.
  const std::vector<std::uint8_t> ids{1, 2, 3, 4, 5, 6, 7};
  ASSERT_TRUE(bus_->send(std::span<const std::uint8_t>(
      pkt_.data(), dxl::encode_fast_sync_read(reg::kPresentPosition, 4, ids, pkt_.storage()))));
  EXPECT_EQ(bus_->receive(s, std::chrono::steady_clock::now() + 20ms), RxResult::kTimeout);
  control_->set_silent(5, false);
  EXPECT_EQ(transact(dxl::encode_ping(5, pkt_.storage()), 5, s, 20ms), RxResult::kOk);
}

TEST_F(HilTest, CorruptedBytesAreRejectedByCrcAndNeverReadAsData) {
  // Given 2 % of status bytes corrupted, reproducibly
  control_->set_faults({.seed = 7, .corrupt_byte_fraction = 0.02});
  const std::uint64_t crc_before = bus_->stats().crc_errors;
  int ok = 0;
  int lost = 0;
  for (int i = 0; i < 300; ++i) {
    std::uint8_t err = 0;
    const auto v = read(6, reg::kModelNumber, 2, &err, 5ms);
    if (v) {
      ++ok;
      EXPECT_EQ(*v, dxl::kModelXL430W250) << "a corrupted reply passed the CRC";
    } else {
      ++lost;
    }
  }
  // Then some replies were lost to CRC failures and every accepted one was right
  EXPECT_GT(lost, 10) << ok << " ok, " << lost << " lost";
  EXPECT_GT(ok, 150) << ok << " ok, " << lost << " lost";
  EXPECT_GT(bus_->stats().crc_errors + bus_->stats().length_errors + bus_->stats().garbage_bytes,
            crc_before);
  const auto st = control_->state();
  EXPECT_GT(st.counters().corrupted_bytes(), 0U);
  control_->clear_faults();
  EXPECT_EQ(read(6, reg::kModelNumber, 2), dxl::kModelXL430W250);
}

TEST_F(HilTest, DroppedStatusPacketsTimeOut) {
  control_->set_faults({.seed = 3, .drop_status_fraction = 1.0});
  StatusPacket s;
  EXPECT_EQ(transact(dxl::encode_ping(1, pkt_.storage()), 1, s, 20ms), RxResult::kTimeout);
  EXPECT_GE(control_->state().counters().dropped_status(), 1U);
}

TEST_F(HilTest, OverloadSetsTheAlertBitAndHardwareErrorUntilReboot) {
  ASSERT_EQ(write(4, reg::kGoalPosition, *read(4, reg::kPresentPosition, 4), 4), 0);
  ASSERT_EQ(write(4, reg::kTorqueEnable, 1, 1), 0);
  // When the servo overloads
  control_->inject_hardware_error(4, dxl::hw_error::kOverload);
  // Then every status carries the alert bit, Hardware Error Status says overload, and the
  // Shutdown setting (default 52 = overheating | electrical shock | overload) took torque off
  std::uint8_t err = 0;
  EXPECT_EQ(read(4, reg::kHardwareErrorStatus, 1, &err), dxl::hw_error::kOverload);
  EXPECT_TRUE(dxl::decode_status_error(err).alert) << dxl::describe_status_error(err);
  StatusPacket s;
  ASSERT_EQ(transact(dxl::encode_ping(4, pkt_.storage()), 4, s), RxResult::kOk);
  EXPECT_EQ(s.error & dxl::kAlertBit, dxl::kAlertBit);
  EXPECT_EQ(read(4, reg::kTorqueEnable, 1), 0);
  // Torque cannot come back on while the error is latched
  (void)write(4, reg::kTorqueEnable, 1, 1);
  EXPECT_EQ(read(4, reg::kTorqueEnable, 1), 0);
  // And a Reboot clears it
  ASSERT_EQ(transact(dxl::encode_reboot(4, pkt_.storage()), 4, s), RxResult::kOk);
  EXPECT_EQ(read(4, reg::kHardwareErrorStatus, 1, &err), 0);
  EXPECT_EQ(err, 0);
  EXPECT_EQ(write(4, reg::kTorqueEnable, 1, 1), 0);
  EXPECT_EQ(read(4, reg::kTorqueEnable, 1), 1);
}

TEST_F(HilTest, RandomBytesOnTheBusDoNotStopTheEmulator) {
  // Given 64 KiB of seeded random bytes in random chunks
  std::mt19937 rng(2024);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<int> len(1, 200);
  std::size_t sent = 0;
  while (sent < 65536) {
    std::vector<std::uint8_t> chunk(static_cast<std::size_t>(len(rng)));
    for (auto& b : chunk) b = static_cast<std::uint8_t>(byte(rng));
    ASSERT_TRUE(serial_->write(chunk, std::chrono::steady_clock::now() + 1s));
    sent += chunk.size();
    if (sent % 4096 < 200) std::this_thread::sleep_for(1ms);
  }
  // Let any false header time out (inter-byte timeout 1.5 ms), then drain what came back
  std::this_thread::sleep_for(20ms);
  serial_->flush_input();
  // Then the process is alive and the next valid packet gets the right answer
  ASSERT_TRUE(hil_->process->running()) << hil_->process->output();
  StatusPacket s;
  ASSERT_EQ(transact(dxl::encode_ping(2, pkt_.storage()), 2, s), RxResult::kOk);
  ASSERT_EQ(s.params().size(), 3U);
  EXPECT_EQ(dxl::get_u16(s.params(), 0), dxl::kModelXM430W350);
  EXPECT_EQ(read(2, reg::kId, 1), 2);
  const auto st = control_->state();
  EXPECT_GT(st.counters().garbage_bytes(), 10000U);
}

TEST_F(HilTest, BackDrivingMovesAJointOnlyWithTorqueOff) {
  // Given the elbow with torque off, when a person moves it to 0.5 rad
  control_->back_drive("elbow", 0.5, 0.0);
  std::this_thread::sleep_for(20ms);
  // Then Present Position reports it through the joint's direction
  const auto counts = read(4, reg::kPresentPosition, 4);
  ASSERT_TRUE(counts);
  const JointConfig& elbow = *config_.joint("elbow");
  EXPECT_NEAR(elbow.to_radians(static_cast<std::int32_t>(*counts)), 0.5, 1.5 * kRadPerCount);
  // With torque on the emulator refuses, naming the servo
  ASSERT_EQ(write(4, reg::kGoalPosition, *counts, 4), 0);
  ASSERT_EQ(write(4, reg::kTorqueEnable, 1, 1), 0);
  try {
    control_->back_drive("elbow", 0.0, 1.0);
    FAIL() << "back-drive with torque on was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("servo 4 has torque on"), std::string::npos) << e.what();
  }
  try {
    control_->back_drive("knee", 0.0, 1.0);
    FAIL() << "unknown joint accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown joint 'knee'"), std::string::npos) << e.what();
  }
}

TEST_F(HilTest, MalformedControlRequestsAreCountedAndAnswered) {
  const std::string error = control_->send_raw_frame(std::string("\xff\xff\xff garbage", 11));
  EXPECT_NE(error.find("malformed request"), std::string::npos) << error;
  // The connection still works.
  EXPECT_EQ(control_->state().servos_size(), 7);
}

TEST(HilCommandLine, HelpExplainsEveryOption) {
  ChildProcess p(ARMLAB_HIL_EXE, {"--help"});
  (void)p.wait_for_line("@@never@@", 3s);
  const std::string out = p.output();
  for (const char* option : {"--config", "--link", "--pace", "--baud", "--control", "--factory",
                             "--physics-step", "--realtime"}) {
    EXPECT_NE(out.find(option), std::string::npos) << option << " missing from --help:\n" << out;
  }
  EXPECT_EQ(p.stop(), 0);
}

TEST(HilCommandLine, BadConfigIsAClearError) {
  TempDir dir;
  ChildProcess p(ARMLAB_HIL_EXE, {"--config", dir.path() + "/missing.yaml"});
  (void)p.wait_for_line("@@never@@", 2s);
  EXPECT_EQ(p.stop(), 1);
}

class PacedHilTest : public HilTest {
 protected:
  void SetUp() override { start({"--pace"}); }
};

TEST_F(PacedHilTest, RepliesTakeAtLeastTheirWireTime) {
  // A 7-servo Fast Sync Read of 10 bytes: instruction 21 bytes, reply 7 + 1 + 7 * 14 = 106
  // bytes; at 1 Mbps that is 1.27 ms on the wire.
  const std::vector<std::uint8_t> ids{1, 2, 3, 4, 5, 6, 7};
  const std::size_t n = dxl::encode_fast_sync_read(reg::kPresentCurrent, 10, ids, pkt_.storage());
  StatusPacket s;
  double best = 1e9;
  for (int i = 0; i < 20; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(bus_->send(std::span<const std::uint8_t>(pkt_.data(), n)));
    ASSERT_EQ(bus_->receive(s, t0 + 50ms), RxResult::kOk);
    best = std::min(best,
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  EXPECT_EQ(s.raw.size(), 106U);
  const double wire = (21.0 + 106.0) * 10.0 / 1e6;
  EXPECT_GE(best, wire * 0.98) << "fastest turnaround " << best * 1e3 << " ms, wire time "
                               << wire * 1e3 << " ms";
  EXPECT_LT(best, wire + 3e-3) << "fastest turnaround " << best * 1e3 << " ms, wire time "
                               << wire * 1e3 << " ms";
}

}  // namespace
}  // namespace armlab::test
