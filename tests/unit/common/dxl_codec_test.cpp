// Unit tests of the Dynamixel Protocol 2.0 codec: CRC, the encoders (byte for byte against
// the ROBOTIS e-manual's worked examples) and byte stuffing. Malformed input, the random
// round trip, Fast Sync Read replies and the error helpers: dxl_codec_robustness_test.cpp.
//
// Worked examples: ROBOTIS e-manual, "DYNAMIXEL Protocol 2.0"
// (https://emanual.robotis.com/docs/en/dxl/protocol2/, source ROBOTIS-GIT/emanual
// docs/en/dxl/protocol2.md), section "Instruction Details"; the first ones are also quoted
// in shared/DYNAMIXEL.md and shared/ARCHITECTURE.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <iomanip>
#include <random>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "armlab/dxl/crc.hpp"
#include "armlab/dxl/packet.hpp"
#include "armlab/dxl/parser.hpp"
#include "armlab/dxl/protocol.hpp"
#include "support/dxl_bytes.hpp"

namespace armlab::dxl {
namespace {

using namespace armlab::dxl::test;

// --- CRC ---------------------------------------------------------------------------------

// Bit-at-a-time reference of the same CRC, to check the table-driven one.
std::uint16_t reference_crc(std::span<const std::uint8_t> bytes) {
  std::uint16_t crc = 0;
  for (const std::uint8_t b : bytes) {
    crc = static_cast<std::uint16_t>(crc ^ (b << 8));
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 0x8000U) != 0 ? static_cast<std::uint16_t>((crc << 1) ^ 0x8005U)
                                 : static_cast<std::uint16_t>(crc << 1);
    }
  }
  return crc;
}

TEST(DxlCrc, CheckValueOf123456789IsFee8) {
  // Given the standard CRC check string
  constexpr std::string_view kCheck = "123456789";
  const Bytes bytes(kCheck.begin(), kCheck.end());
  // Then CRC-16 (0x8005, init 0, not reflected) gives the catalogue check value.
  EXPECT_EQ(0xFEE8, crc16(bytes));
  static_assert(crc16(std::array<std::uint8_t, 9>{'1', '2', '3', '4', '5', '6', '7', '8', '9'}) ==
                0xFEE8);
}

TEST(DxlCrc, EmptyInputIsZeroAndUpdatesChain) {
  EXPECT_EQ(0, crc16({}));
  const Bytes data = from_hex("FF FF FD 00 01 07 00 02 84 00 04 00");
  const std::span<const std::uint8_t> all(data);
  for (std::size_t cut = 0; cut <= data.size(); ++cut) {
    EXPECT_EQ(crc16(all), crc16_update(crc16(all.first(cut)), all.subspan(cut))) << "cut " << cut;
  }
}

TEST(DxlCrc, TableMatchesBitwiseReference) {
  std::mt19937 rng(1234);
  for (int i = 0; i < 200; ++i) {
    Bytes data(rng() % 300);
    for (auto& b : data) b = static_cast<std::uint8_t>(rng());
    ASSERT_EQ(reference_crc(data), crc16(data)) << "data " << hex(data);
  }
}

// --- worked examples (e-manual "Instruction Details") -------------------------------------

TEST(DxlWorkedExample, PingId1) {
  // e-manual Ping (0x01), Example 1.
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 01 03 00 01 19 4E"),
                         encoded([](auto out) { return encode_ping(1, out); })));
}

TEST(DxlWorkedExample, PingStatusFromXm430W210) {
  // e-manual Ping (0x01), Example 1: model 1030 (0x0406), firmware 38 (0x26).
  const std::array<std::uint8_t, 3> params{0x06, 0x04, 0x26};
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D"),
                         encoded([&](auto out) { return encode_status(1, 0, params, out); })));
}

TEST(DxlWorkedExample, BroadcastPingAndSecondStatus) {
  // e-manual Ping (0x01), Example 2: broadcast ping and ID 2's status.
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 FE 03 00 01 31 42"),
                         encoded([](auto out) { return encode_ping(kBroadcastId, out); })));
  const std::array<std::uint8_t, 3> params{0x06, 0x04, 0x26};
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 02 07 00 55 00 06 04 26 6F 6D"),
                         encoded([&](auto out) { return encode_status(2, 0, params, out); })));
}

TEST(DxlWorkedExample, ReadPresentPositionAndStatus166) {
  // e-manual Read (0x02): ID 1, Present Position (132), 4 bytes = 166.
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 01 07 00 02 84 00 04 00 1D 15"),
                         encoded([](auto out) { return encode_read(1, 132, 4, out); })));
  std::array<std::uint8_t, 4> value{};
  put_u32(value, 0, 166);
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0"),
                         encoded([&](auto out) { return encode_status(1, 0, value, out); })));
}

TEST(DxlWorkedExample, WriteGoalPosition512AndStatus) {
  // e-manual Write (0x03): ID 1, Goal Position (116) = 512.
  std::array<std::uint8_t, 4> value{};
  put_u32(value, 0, 512);
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89"),
                         encoded([&](auto out) { return encode_write(1, 116, value, out); })));
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 01 04 00 55 00 A1 0C"),
                         encoded([](auto out) { return encode_status(1, 0, {}, out); })));
}

TEST(DxlWorkedExample, RegWriteGoalVelocity200) {
  // e-manual Reg Write (0x04): ID 1, Goal Velocity (104) = 200.
  std::array<std::uint8_t, 4> value{};
  put_u32(value, 0, 200);
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 01 09 00 04 68 00 C8 00 00 00 AE 8E"),
                         encoded([&](auto out) { return encode_reg_write(1, 104, value, out); })));
}

TEST(DxlWorkedExample, Action) {
  // e-manual Action (0x05): ID 1.
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 01 03 00 05 02 CE"),
                         encoded([](auto out) { return encode_action(1, out); })));
}

TEST(DxlWorkedExample, FactoryResetAllButId) {
  // e-manual Factory Reset (0x06): ID 1, option 0x01 (reset all except ID).
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 01 04 00 06 01 A1 E6"), encoded([](auto out) {
                           return encode_factory_reset(1, FactoryResetMode::kAllButId, out);
                         })));
}

TEST(DxlWorkedExample, Reboot) {
  // e-manual Reboot (0x08): ID 1.
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 01 03 00 08 2F 4E"),
                         encoded([](auto out) { return encode_reboot(1, out); })));
}

TEST(DxlWorkedExample, ClearMultiTurn) {
  // e-manual Clear (0x10): ID 1, option 0x01 with 44 58 4C 22.
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 01 08 00 10 01 44 58 4C 22 B1 DC"),
                         encoded([](auto out) { return encode_clear_multi_turn(1, out); })));
}

TEST(DxlWorkedExample, ControlTableBackupStore) {
  // e-manual Control Table Backup (0x20), Example 1: ID 1, store.
  EXPECT_TRUE(
      same_bytes(from_hex("FF FF FD 00 01 08 00 20 01 43 54 52 4C 16 F5"),
                 encoded([](auto out) { return encode_control_table_backup(1, true, out); })));
}

TEST(DxlWorkedExample, ControlTableBackupRestoreUpToCrc) {
  // e-manual Control Table Backup (0x20), Example 2 (restore) prints
  // FF FF FD 00 01 08 00 20 02 43 54 52 4C 92 F5, but 92 F5 fails the CRC that reproduces
  // every other example on the page (it gives 9E F5): a typo there. So only the bytes up to
  // the CRC are compared with the e-manual, and the CRC with the computed value.
  const Bytes manual = from_hex("FF FF FD 00 01 08 00 20 02 43 54 52 4C 92 F5");
  const Bytes actual = encoded([](auto out) { return encode_control_table_backup(1, false, out); });
  ASSERT_EQ(manual.size(), actual.size()) << hex(actual);
  const std::span<const std::uint8_t> body(actual.data(), actual.size() - 2);
  EXPECT_TRUE(same_bytes(std::span(manual).first(manual.size() - 2), body));
  EXPECT_EQ(crc16(body), get_u16(actual, actual.size() - 2)) << hex(actual);
  EXPECT_NE(crc16(body), get_u16(manual, manual.size() - 2)) << "the e-manual CRC now checks";
}

TEST(DxlWorkedExample, SyncReadPresentPositionIds1And2) {
  // e-manual Sync Read (0x82): IDs 1, 2, Present Position (132), 4 bytes; ID 2's status 2079.
  const std::array<std::uint8_t, 2> ids{1, 2};
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA"),
                         encoded([&](auto out) { return encode_sync_read(132, 4, ids, out); })));
  std::array<std::uint8_t, 4> value{};
  put_u32(value, 0, 2079);
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 02 08 00 55 00 1F 08 00 00 BA BE"),
                         encoded([&](auto out) { return encode_status(2, 0, value, out); })));
}

TEST(DxlWorkedExample, SyncWriteGoalPosition150And170) {
  // e-manual Sync Write (0x83): Goal Position (116), ID 1 = 150, ID 2 = 170.
  const std::array<std::uint8_t, 2> ids{1, 2};
  std::array<std::uint8_t, 8> data{};
  put_u32(data, 0, 150);
  put_u32(data, 4, 170);
  EXPECT_TRUE(same_bytes(
      from_hex("FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87"),
      encoded([&](auto out) { return encode_sync_write(116, 4, ids, data, out); })));
}

TEST(DxlWorkedExample, FastSyncReadIds3_7_4) {
  // e-manual Fast Sync Read (0x8A): IDs 3, 7, 4, Present Position (132), 4 bytes.
  const std::array<std::uint8_t, 3> ids{3, 7, 4};
  EXPECT_TRUE(
      same_bytes(from_hex("FF FF FD 00 FE 0A 00 8A 84 00 04 00 03 07 04 20 F2"),
                 encoded([&](auto out) { return encode_fast_sync_read(132, 4, ids, out); })));
}

TEST(DxlWorkedExample, FastSyncReadStatus) {
  // e-manual Fast Sync Read (0x8A), the reply: ID 3 = 166, ID 7 = 2079, ID 4 = 1023, one
  // packet from 0xFE with a running CRC after each slot.
  std::array<std::uint8_t, 12> data{};
  put_u32(data, 0, 166);
  put_u32(data, 4, 2079);
  put_u32(data, 8, 1023);
  const std::span<const std::uint8_t> d(data);
  const std::array<FastSlot, 3> slots{FastSlot{3, 0, d.subspan(0, 4)},
                                      FastSlot{7, 0, d.subspan(4, 4)},
                                      FastSlot{4, 0, d.subspan(8, 4)}};
  std::array<std::size_t, 3> ends{};
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 FE 19 00 55 "
                                  "00 03 A6 00 00 00 84 08 "
                                  "00 07 1F 08 00 00 16 CA "
                                  "00 04 FF 03 00 00 D1 9E"),
                         encoded([&](auto out) { return encode_fast_status(slots, out, ends); })));
  EXPECT_EQ(16U, ends[0]);
  EXPECT_EQ(24U, ends[1]);
  EXPECT_EQ(32U, ends[2]);
}

TEST(DxlWorkedExample, BulkReadAndStatuses) {
  // e-manual Bulk Read (0x92): ID 1 Present Input Voltage (144, 2 bytes) = 119, ID 2 Present
  // Temperature (146, 1 byte) = 36.
  const std::array<BulkReadItem, 2> items{BulkReadItem{1, 144, 2}, BulkReadItem{2, 146, 1}};
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 FE 0D 00 92 01 90 00 02 00 02 92 00 01 00 1A 05"),
                         encoded([&](auto out) { return encode_bulk_read(items, out); })));
  const std::array<std::uint8_t, 2> voltage{0x77, 0x00};
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 01 06 00 55 00 77 00 C3 69"),
                         encoded([&](auto out) { return encode_status(1, 0, voltage, out); })));
  const std::array<std::uint8_t, 1> temperature{36};
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 02 05 00 55 00 24 8B A9"),
                         encoded([&](auto out) { return encode_status(2, 0, temperature, out); })));
}

TEST(DxlWorkedExample, BulkWrite) {
  // e-manual Bulk Write (0x93): ID 1 Max Voltage Limit (32, 2 bytes) = 160, ID 2 Temperature
  // Limit (31, 1 byte) = 80.
  const std::array<std::uint8_t, 2> max_voltage{0xA0, 0x00};
  const std::array<std::uint8_t, 1> temperature_limit{80};
  const std::array<BulkWriteItem, 2> items{BulkWriteItem{1, 32, max_voltage},
                                           BulkWriteItem{2, 31, temperature_limit}};
  EXPECT_TRUE(
      same_bytes(from_hex("FF FF FD 00 FE 10 00 93 01 20 00 02 00 A0 00 02 1F 00 01 00 50 B7 68"),
                 encoded([&](auto out) { return encode_bulk_write(items, out); })));
}

TEST(DxlWorkedExample, FastBulkReadUpToCrc) {
  // e-manual Fast Bulk Read (0x9A): ID 3 Present Position (132, 4), ID 7 Present PWM (124, 2),
  // ID 4 Present Temperature (146, 1). The page prints CRC 20 F2, the Fast Sync Read
  // example's CRC copied; the CRC of these bytes is DA 2D. Bytes up to the CRC are compared
  // with the e-manual, the CRC with the computed value.
  const Bytes manual =
      from_hex("FF FF FD 00 FE 12 00 9A 03 84 00 04 00 07 7C 00 02 00 04 92 00 01 00 20 F2");
  const std::array<BulkReadItem, 3> items{BulkReadItem{3, 132, 4}, BulkReadItem{7, 124, 2},
                                          BulkReadItem{4, 146, 1}};
  const Bytes actual = encoded([&](auto out) { return encode_fast_bulk_read(items, out); });
  ASSERT_EQ(manual.size(), actual.size()) << hex(actual);
  const std::span<const std::uint8_t> body(actual.data(), actual.size() - 2);
  EXPECT_TRUE(same_bytes(std::span(manual).first(manual.size() - 2), body));
  EXPECT_EQ(0x2DDA, get_u16(actual, actual.size() - 2)) << hex(actual);
}

TEST(DxlWorkedExample, FastBulkReadStatus) {
  // e-manual Fast Bulk Read (0x9A), the reply: ID 3 = 166 (4 bytes), ID 7 = 421 (2 bytes),
  // ID 4 = 31 (1 byte). Its slot CRCs all check.
  const std::array<std::uint8_t, 4> position{0xA6, 0x00, 0x00, 0x00};
  const std::array<std::uint8_t, 2> pwm{0xA5, 0x01};
  const std::array<std::uint8_t, 1> temperature{0x1F};
  const std::array<FastSlot, 3> slots{FastSlot{3, 0, position}, FastSlot{7, 0, pwm},
                                      FastSlot{4, 0, temperature}};
  std::array<std::size_t, 3> ends{};
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 FE 14 00 55 "
                                  "00 03 A6 00 00 00 67 A4 "
                                  "00 07 A5 01 24 74 "
                                  "00 04 1F D9 C1"),
                         encoded([&](auto out) { return encode_fast_status(slots, out, ends); })));
  EXPECT_EQ(16U, ends[0]);
  EXPECT_EQ(22U, ends[1]);
  EXPECT_EQ(27U, ends[2]);
}

TEST(DxlWorkedExample, EveryExampleParsesBackToItself) {
  // Given every e-manual packet whose CRC checks
  const std::vector<std::string_view> examples{
      "FF FF FD 00 01 03 00 01 19 4E",
      "FF FF FD 00 01 07 00 55 00 06 04 26 65 5D",
      "FF FF FD 00 FE 03 00 01 31 42",
      "FF FF FD 00 02 07 00 55 00 06 04 26 6F 6D",
      "FF FF FD 00 01 07 00 02 84 00 04 00 1D 15",
      "FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0",
      "FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89",
      "FF FF FD 00 01 04 00 55 00 A1 0C",
      "FF FF FD 00 01 09 00 04 68 00 C8 00 00 00 AE 8E",
      "FF FF FD 00 01 03 00 05 02 CE",
      "FF FF FD 00 01 04 00 06 01 A1 E6",
      "FF FF FD 00 01 03 00 08 2F 4E",
      "FF FF FD 00 01 08 00 10 01 44 58 4C 22 B1 DC",
      "FF FF FD 00 01 08 00 20 01 43 54 52 4C 16 F5",
      "FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA",
      "FF FF FD 00 02 08 00 55 00 1F 08 00 00 BA BE",
      "FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87",
      "FF FF FD 00 FE 0A 00 8A 84 00 04 00 03 07 04 20 F2",
      "FF FF FD 00 FE 19 00 55 00 03 A6 00 00 00 84 08 00 07 1F 08 00 00 16 CA 00 04 FF 03 "
      "00 00 D1 9E",
      "FF FF FD 00 FE 0D 00 92 01 90 00 02 00 02 92 00 01 00 1A 05",
      "FF FF FD 00 01 06 00 55 00 77 00 C3 69",
      "FF FF FD 00 02 05 00 55 00 24 8B A9",
      "FF FF FD 00 FE 10 00 93 01 20 00 02 00 A0 00 02 1F 00 01 00 50 B7 68",
      "FF FF FD 00 FE 14 00 55 00 03 A6 00 00 00 67 A4 00 07 A5 01 24 74 00 04 1F D9 C1",
  };
  for (const std::string_view text : examples) {
    const Bytes bytes = from_hex(text);
    // When each is fed to a fresh parser
    StreamParser parser;
    const std::vector<Parsed> got = parse_all(parser, bytes);
    // Then exactly that packet comes out, with ID, instruction and (for a status) error.
    ASSERT_EQ(1U, got.size()) << text;
    EXPECT_TRUE(same_bytes(bytes, got[0].raw)) << text;
    EXPECT_EQ(bytes[4], got[0].id) << text;
    EXPECT_EQ(bytes[7], got[0].instruction) << text;
    const bool status = bytes[7] == 0x55;
    const std::size_t params_at = status ? 9 : 8;
    EXPECT_TRUE(same_bytes(std::span(bytes).subspan(params_at, bytes.size() - params_at - 2),
                           got[0].params))
        << text;
    if (status) {
      EXPECT_EQ(bytes[8], got[0].error) << text;
    }
  }
}

// --- byte stuffing --------------------------------------------------------------------------

TEST(DxlStuffing, HeaderPatternInParamsGetsFdLenAndCrcCountIt) {
  // Given a Write whose data holds FF FF FD 00 (a header inside the parameters)
  const std::array<std::uint8_t, 4> data{0xFF, 0xFF, 0xFD, 0x00};
  // When it is encoded
  const Bytes packet = encoded([&](auto out) { return encode_write(1, 116, data, out); });
  // Then an FD follows FF FF FD, LEN = 10 counts it, and the CRC covers the stuffed bytes
  // (expected bytes computed independently of this codec).
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 01 0A 00 03 74 00 FF FF FD FD 00 21 E7"), packet));
  ASSERT_EQ(17U, packet.size());
  EXPECT_EQ(10, get_u16(packet, 5));
  EXPECT_EQ(crc16(std::span(packet).first(15)), get_u16(packet, 15));
  // And destuff() of INST..PARAMS gives back the instruction and the original parameters.
  std::array<std::uint8_t, 16> body{};
  const std::size_t n = destuff(std::span(packet).subspan(7, 8), body);
  EXPECT_TRUE(same_bytes(from_hex("03 74 00 FF FF FD 00"), std::span(body).first(n)));
}

TEST(DxlStuffing, StuffAndDestuffEdgeCases) {
  struct Case {
    std::string_view body;
    std::string_view stuffed;
  };
  const std::vector<Case> cases{
      {"", ""},
      {"03", "03"},
      {"FF FD", "FF FD"},
      {"FF FF", "FF FF"},
      {"FF FF FE", "FF FF FE"},
      {"FF FF FD", "FF FF FD FD"},        // at the very end, before the CRC
      {"FF FF FD 00", "FF FF FD FD 00"},  // a whole header
      {"FF FF FD FD", "FF FF FD FD FD"},  // already looks stuffed: stuffed again
      {"FF FF FF FD", "FF FF FF FD FD"},  // longer run of FF
      {"FD FF FF FD", "FD FF FF FD FD"},
      {"FF FF FD FF FF FD", "FF FF FD FD FF FF FD FD"},  // back to back
      {"FF FF FD FF FD", "FF FF FD FD FF FD"},           // the inserted FD breaks the second
      {"FF FF FD FD FF FF FD FD", "FF FF FD FD FD FF FF FD FD FD"},
      {"01 FF FF FD 02 FF FF FD", "01 FF FF FD FD 02 FF FF FD FD"},
  };
  for (const Case& c : cases) {
    const Bytes body = from_hex(c.body);
    const Bytes want = from_hex(c.stuffed);
    std::array<std::uint8_t, 64> out{};
    const std::size_t n = stuff(body, out);
    EXPECT_TRUE(same_bytes(want, std::span(out).first(n))) << "stuff(" << c.body << ")";
    std::array<std::uint8_t, 64> back{};
    const std::size_t m = destuff(want, back);
    EXPECT_TRUE(same_bytes(body, std::span(back).first(m))) << "destuff(" << c.stuffed << ")";
  }
}

TEST(DxlStuffing, StuffReturnsZeroWhenOutputTooSmall) {
  const Bytes body = from_hex("03 FF FF FD 00");
  std::array<std::uint8_t, 6> exact{};
  EXPECT_EQ(6U, stuff(body, exact));
  std::array<std::uint8_t, 5> short_by_the_fd{};
  EXPECT_EQ(0U, stuff(body, short_by_the_fd));
  std::array<std::uint8_t, 4> short_by_two{};
  EXPECT_EQ(0U, stuff(body, short_by_two));
}

TEST(DxlStuffing, InstructionByteStartsThePattern) {
  // Given instruction byte FF and parameters FF FD: INST..PARAMS reads FF FF FD
  const std::array<std::uint8_t, 2> params{0xFF, 0xFD};
  const Bytes packet = encoded([&](auto out) { return encode_packet(1, 0xFF, params, out); });
  // Then the stuffing covers the instruction byte too (LEN 6 = INST + 2 + FD + CRC).
  EXPECT_TRUE(same_bytes(from_hex("FF FF FD 00 01 06 00 FF FF FD FD F8 D3"), packet));
  // And the parser gives back the instruction and the two parameters.
  StreamParser parser;
  const std::vector<Parsed> got = parse_all(parser, packet);
  ASSERT_EQ(1U, got.size());
  EXPECT_EQ(0xFF, got[0].instruction);
  EXPECT_TRUE(same_bytes(params, got[0].params));
}

}  // namespace
}  // namespace armlab::dxl
