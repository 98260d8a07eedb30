// Unit tests of the Dynamixel Protocol 2.0 codec's edges: malformed input and small
// buffers, a seeded random encode -> parse round trip, Fast Sync Read replies and the
// error-byte and register helpers. The worked examples and stuffing: dxl_codec_test.cpp.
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

// --- malformed input and small buffers -------------------------------------------------------

TEST(DxlEncoder, ReturnsZeroWhenTheBufferIsTooSmall) {
  std::array<std::uint8_t, kMaxPacketSize> buffer{};
  const std::span<std::uint8_t> out(buffer);
  EXPECT_EQ(10U, encode_ping(1, out.first(10)));
  EXPECT_EQ(0U, encode_ping(1, out.first(9)));
  EXPECT_EQ(0U, encode_ping(1, out.first(0)));
  EXPECT_EQ(14U, encode_read(1, 132, 4, out.first(14)));
  EXPECT_EQ(0U, encode_read(1, 132, 4, out.first(13)));
  // A Write of FF FF FD needs 16 bytes once stuffed, 15 without.
  const std::array<std::uint8_t, 3> data{0xFF, 0xFF, 0xFD};
  EXPECT_EQ(16U, encode_write(1, 116, data, out.first(16)));
  EXPECT_EQ(0U, encode_write(1, 116, data, out.first(15)));
  const std::array<std::uint8_t, 2> ids{1, 2};
  EXPECT_EQ(16U, encode_sync_read(132, 4, ids, out.first(16)));
  EXPECT_EQ(0U, encode_sync_read(132, 4, ids, out.first(15)));
  EXPECT_EQ(11U, encode_status(1, 0, {}, out.first(11)));
  EXPECT_EQ(0U, encode_status(1, 0, {}, out.first(10)));
}

TEST(DxlEncoder, LargestPacketFitsAndOneMoreByteDoesNot) {
  std::array<std::uint8_t, 2 * kMaxPacketSize> buffer{};
  const Bytes params(kMaxParams, 0x11);
  EXPECT_EQ(kMaxPacketSize, encode_packet(1, 0x03, params, buffer));
  const Bytes too_many(kMaxParams + 1, 0x11);
  EXPECT_EQ(0U, encode_packet(1, 0x03, too_many, buffer));
  // The largest parameter block no longer fits once stuffing adds a byte.
  Bytes stuffed = params;
  stuffed[10] = 0xFF;
  stuffed[11] = 0xFF;
  stuffed[12] = 0xFD;
  EXPECT_EQ(0U, encode_packet(1, 0x03, stuffed, buffer));
  EXPECT_EQ(0U, encode_status(1, 0, params, buffer));  // error byte + params is one too many
  const Bytes status_params(kMaxParams - 1, 0x22);
  EXPECT_EQ(kMaxPacketSize, encode_status(1, 0, status_params, buffer));
}

TEST(DxlEncoder, RejectsMalformedGroupParameters) {
  std::array<std::uint8_t, kMaxPacketSize> out{};
  const std::array<std::uint8_t, 2> ids{1, 2};
  const std::array<std::uint8_t, 8> data8{};
  const std::array<std::uint8_t, 7> data7{};
  const std::array<std::uint8_t, 9> data9{};
  // Sync Write: data must be ids.size() * length bytes, ids not empty.
  EXPECT_GT(encode_sync_write(116, 4, ids, data8, out), 0U);
  EXPECT_EQ(0U, encode_sync_write(116, 4, ids, data7, out));
  EXPECT_EQ(0U, encode_sync_write(116, 4, ids, data9, out));
  EXPECT_EQ(0U, encode_sync_write(116, 4, {}, {}, out));
  EXPECT_EQ(0U, encode_sync_write(116, 2, ids, data8, out));
  // Sync Read / Fast Sync Read with no IDs.
  EXPECT_EQ(0U, encode_sync_read(132, 4, {}, out));
  EXPECT_EQ(0U, encode_fast_sync_read(132, 4, {}, out));
  // Bulk instructions with no items.
  EXPECT_EQ(0U, encode_bulk_read({}, out));
  EXPECT_EQ(0U, encode_fast_bulk_read({}, out));
  EXPECT_EQ(0U, encode_bulk_write({}, out));
  // A Bulk Write whose data exceeds the packet.
  const Bytes big(kMaxParams, 0);
  const std::array<BulkWriteItem, 1> too_big{BulkWriteItem{1, 116, big}};
  EXPECT_EQ(0U, encode_bulk_write(too_big, out));
  // Too many IDs for one packet.
  const Bytes many_ids(kMaxParams, 1);
  EXPECT_EQ(0U, encode_sync_read(132, 4, many_ids, out));
  // Fast status: no slots, too small a buffer, too few slot_ends.
  const std::array<std::uint8_t, 4> d{};
  const std::array<FastSlot, 2> slots{FastSlot{1, 0, d}, FastSlot{2, 0, d}};
  EXPECT_EQ(24U, encode_fast_status(slots, out));
  EXPECT_EQ(0U, encode_fast_status({}, out));
  EXPECT_EQ(0U, encode_fast_status(slots, std::span(out).first(23)));
  std::array<std::size_t, 1> one_end{};
  EXPECT_EQ(0U, encode_fast_status(slots, out, one_end));
}

// --- randomized round trip ---------------------------------------------------------------------

// Raise for a soak run (or set ARMLAB_RANDOM_CASES); ARMLAB_RANDOM_SEED picks another seed.
constexpr std::uint32_t kRoundTripCases = 5000;
constexpr std::uint32_t kDefaultSeed = 20240611;

// Parameters of random length, often with FF FF FD (and look-alike) runs spliced in.
Bytes random_params(std::mt19937& rng, std::size_t max_len) {
  Bytes p(rng() % (max_len + 1));
  for (auto& b : p) {
    const auto r = rng() % 8;
    b = r == 0   ? std::uint8_t{0xFF}
        : r == 1 ? std::uint8_t{0xFD}
                 : static_cast<std::uint8_t>(rng());
  }
  if (rng() % 4 != 0) {
    static const std::array<Bytes, 5> kRuns{Bytes{0xFF, 0xFF, 0xFD}, Bytes{0xFF, 0xFF, 0xFD, 0xFD},
                                            Bytes{0xFF, 0xFF, 0xFD, 0x00}, Bytes{0xFF, 0xFF},
                                            Bytes{0xFF, 0xFF, 0xFF, 0xFD}};
    const auto runs = 1 + rng() % 4;
    for (unsigned i = 0; i < runs && p.size() + 4 <= max_len; ++i) {
      const Bytes& run = kRuns[rng() % kRuns.size()];
      const auto at = static_cast<std::ptrdiff_t>(rng() % (p.size() + 1));
      p.insert(p.begin() + at, run.begin(), run.end());
    }
  }
  return p;
}

TEST(DxlRoundTrip, RandomInstructionPacketsParseBackIdentical) {
  const std::uint32_t seed = env_or("ARMLAB_RANDOM_SEED", kDefaultSeed);
  const std::uint32_t cases = env_or("ARMLAB_RANDOM_CASES", kRoundTripCases);
  std::mt19937 rng(seed);
  StreamParser parser;
  int failures = 0;
  std::uint32_t stuffed_cases = 0;
  for (std::uint32_t i = 0; i < cases && failures < 5; ++i) {
    // Given a random ID (sometimes broadcast), instruction (not Status) and parameters
    const auto id = rng() % 10 == 0 ? kBroadcastId : static_cast<std::uint8_t>(rng() % 253);
    auto instruction = static_cast<std::uint8_t>(rng());
    if (instruction == static_cast<std::uint8_t>(Instruction::kStatus)) instruction = 0x03;
    const Bytes params = random_params(rng, 300);
    // When it is encoded and parsed
    const Bytes packet =
        encoded([&](auto out) { return encode_packet(id, instruction, params, out); });
    const std::vector<Parsed> got = parse_all(parser, packet);
    // Then one packet comes back with the same ID, instruction and parameters.
    const bool ok =
        !packet.empty() && got.size() == 1 && got[0].id == id &&
        got[0].instruction == instruction && got[0].params == params && got[0].raw == packet &&
        std::size_t{get_u16(packet, 5)} == packet.size() - kPrefixSize && parser.pending() == 0;
    if (packet.size() > params.size() + 10) ++stuffed_cases;
    if (!ok) {
      ++failures;
      ADD_FAILURE() << "seed " << seed << " case " << i << ": id " << int{id} << " instruction 0x"
                    << std::hex << int{instruction} << std::dec << " params (" << params.size()
                    << "): " << hex(params) << "\n  packet: " << hex(packet) << "\n  parsed "
                    << got.size() << " packet(s)"
                    << (got.empty() ? std::string() : ", params: " + hex(got[0].params));
    }
  }
  EXPECT_EQ(cases, parser.stats().packets) << "seed " << seed;
  EXPECT_EQ(0U, parser.stats().garbage_bytes + parser.stats().crc_errors +
                    parser.stats().length_errors + parser.stats().stuffing_errors)
      << "seed " << seed;
  // The generator must really exercise stuffing.
  EXPECT_GT(stuffed_cases, cases / 4) << "seed " << seed;
}

TEST(DxlRoundTrip, RandomStatusPacketsParseBackIdentical) {
  const std::uint32_t seed = env_or("ARMLAB_RANDOM_SEED", kDefaultSeed) + 1;
  const std::uint32_t cases = env_or("ARMLAB_RANDOM_CASES", kRoundTripCases);
  std::mt19937 rng(seed);
  StreamParser parser;
  int failures = 0;
  for (std::uint32_t i = 0; i < cases && failures < 5; ++i) {
    // Given a random servo ID (0xFE is reserved for Fast replies), error byte and parameters
    const auto id = static_cast<std::uint8_t>(rng() % 253);
    const auto error = static_cast<std::uint8_t>(rng());
    const Bytes params = random_params(rng, 300);
    // When encoded and parsed
    const Bytes packet = encoded([&](auto out) { return encode_status(id, error, params, out); });
    const std::vector<Parsed> got = parse_all(parser, packet);
    // Then the same status comes back.
    const bool ok = !packet.empty() && got.size() == 1 && got[0].id == id &&
                    got[0].instruction == 0x55 && got[0].error == error &&
                    got[0].params == params && got[0].raw == packet;
    if (!ok) {
      ++failures;
      ADD_FAILURE() << "seed " << seed << " case " << i << ": id " << int{id} << " error 0x"
                    << std::hex << int{error} << std::dec << " params (" << params.size()
                    << "): " << hex(params) << "\n  packet: " << hex(packet) << "\n  parsed "
                    << got.size() << " packet(s)"
                    << (got.empty() ? std::string() : ", params: " + hex(got[0].params));
    }
  }
  EXPECT_EQ(cases, parser.stats().packets) << "seed " << seed;
}

TEST(DxlRoundTrip, RandomBodiesStuffAndDestuffBack) {
  const std::uint32_t seed = env_or("ARMLAB_RANDOM_SEED", kDefaultSeed) + 2;
  const std::uint32_t cases = env_or("ARMLAB_RANDOM_CASES", kRoundTripCases);
  std::mt19937 rng(seed);
  for (std::uint32_t i = 0; i < cases; ++i) {
    const Bytes body = random_params(rng, 200);
    std::array<std::uint8_t, 400> stuffed{};
    const std::size_t n = stuff(body, stuffed);
    const std::span<const std::uint8_t> s(stuffed.data(), n);
    // A stuffed body never holds FF FF FD without a following FD.
    bool clean = true;
    for (std::size_t k = 2; k < n; ++k) {
      if (s[k] == 0xFD && s[k - 1] == 0xFF && s[k - 2] == 0xFF) {
        if (k + 1 >= n || s[k + 1] != 0xFD) clean = false;
        ++k;
      }
    }
    std::array<std::uint8_t, 400> back{};
    const std::size_t m = destuff(s, back);
    ASSERT_TRUE(clean && same_bytes(body, std::span(back).first(m)))
        << "seed " << seed << " case " << i << " body " << hex(body) << "\n  stuffed " << hex(s);
  }
}

// --- Fast Sync Read replies ---------------------------------------------------------------------

struct Slot {
  std::size_t index;
  std::uint8_t id;
  std::uint8_t error;
  Bytes data;
  bool crc_ok;
};

Packet fast_packet(std::span<const std::uint8_t> raw) {
  Packet p;
  p.id = raw[4];
  p.instruction = raw[7];
  p.raw = raw;
  return p;
}

bool slots_of(const Packet& packet, std::span<const std::uint16_t> lengths,
              std::vector<Slot>& out) {
  out.clear();
  return for_each_fast_slot(
      packet, lengths,
      [&](std::size_t i, std::uint8_t id, std::uint8_t error, std::span<const std::uint8_t> data,
          bool crc_ok) {
        out.push_back({i, id, error, Bytes(data.begin(), data.end()), crc_ok});
      });
}

TEST(DxlFastStatus, SlotsHaveValidRunningCrcsAndEnds) {
  // Given three servos answering 4, 2 and 10 bytes, one with an error byte set
  const Bytes a = from_hex("A6 00 00 00");
  const Bytes b = from_hex("FF FD");
  const Bytes c = from_hex("FF FF FD 00 01 02 03 04 05 06");  // not stuffed in a Fast reply
  const std::array<FastSlot, 3> slots{FastSlot{3, 0x00, a}, FastSlot{7, 0x84, b},
                                      FastSlot{4, 0x00, c}};
  std::array<std::size_t, 3> ends{};
  // When the reply is encoded
  const Bytes raw = encoded([&](auto out) { return encode_fast_status(slots, out, ends); });
  // Then its size is header + 0x55 + slots, LEN = 1 + sum(len + 4), no stuffing
  ASSERT_EQ(8U + (4 + 4) + (2 + 4) + (10 + 4), raw.size()) << hex(raw);
  EXPECT_EQ(raw.size() - kPrefixSize, get_u16(raw, 5));
  EXPECT_EQ(kBroadcastId, raw[4]);
  EXPECT_EQ(0x55, raw[7]);
  // And slot_ends mark where each slot's CRC ends; each CRC runs from the first header byte.
  EXPECT_EQ(16U, ends[0]);
  EXPECT_EQ(22U, ends[1]);
  EXPECT_EQ(raw.size(), ends[2]);
  for (const std::size_t end : ends) {
    EXPECT_EQ(crc16(std::span(raw).first(end - 2)), get_u16(raw, end - 2))
        << "slot ending at " << end;
  }
  // And for_each_fast_slot walks them in order with the right IDs, errors and data.
  const std::array<std::uint16_t, 3> lengths{4, 2, 10};
  std::vector<Slot> got;
  ASSERT_TRUE(slots_of(fast_packet(raw), lengths, got));
  ASSERT_EQ(3U, got.size());
  EXPECT_EQ(3, got[0].id);
  EXPECT_EQ(7, got[1].id);
  EXPECT_EQ(4, got[2].id);
  EXPECT_EQ(0x84, got[1].error);
  EXPECT_TRUE(same_bytes(a, got[0].data));
  EXPECT_TRUE(same_bytes(b, got[1].data));
  EXPECT_TRUE(same_bytes(c, got[2].data));
  for (const Slot& s : got) EXPECT_TRUE(s.crc_ok) << "slot " << s.index;
  // And the whole reply passes the parser raw (its last CRC is the packet's).
  StreamParser parser;
  const std::vector<Parsed> parsed = parse_all(parser, raw);
  ASSERT_EQ(1U, parsed.size());
  EXPECT_TRUE(same_bytes(raw, parsed[0].raw));
  std::vector<Slot> via_parser;
  Packet p = fast_packet(parsed[0].raw);
  EXPECT_TRUE(slots_of(p, lengths, via_parser));
  EXPECT_EQ(3U, via_parser.size());
}

TEST(DxlFastStatus, CorruptedSlotReportsCrcFailureFromThereOn) {
  const Bytes raw = from_hex(
      "FF FF FD 00 FE 19 00 55 00 03 A6 00 00 00 84 08 00 07 1F 08 00 00 "
      "16 CA 00 04 FF 03 00 00 D1 9E");
  const std::array<std::uint16_t, 3> lengths{4, 4, 4};
  std::vector<Slot> got;
  // Given the e-manual reply with one data byte of the second slot flipped
  Bytes bad = raw;
  bad[18] ^= 0x01;
  // Then slot 0 checks, slot 1 does not, and slot 2 (whose CRC covers slot 1) does not either.
  ASSERT_TRUE(slots_of(fast_packet(bad), lengths, got));
  ASSERT_EQ(3U, got.size());
  EXPECT_TRUE(got[0].crc_ok);
  EXPECT_FALSE(got[1].crc_ok);
  EXPECT_FALSE(got[2].crc_ok);
  EXPECT_EQ(0x1E, got[1].data[0]);
  // Given only the last slot's data flipped: only the last slot fails.
  bad = raw;
  bad[27] ^= 0x40;
  ASSERT_TRUE(slots_of(fast_packet(bad), lengths, got));
  EXPECT_TRUE(got[0].crc_ok);
  EXPECT_TRUE(got[1].crc_ok);
  EXPECT_FALSE(got[2].crc_ok);
  // Given the first slot's CRC bytes damaged: slot 0 fails, and so do the later ones.
  bad = raw;
  bad[15] ^= 0xFF;
  ASSERT_TRUE(slots_of(fast_packet(bad), lengths, got));
  EXPECT_FALSE(got[0].crc_ok);
  EXPECT_FALSE(got[1].crc_ok);
  EXPECT_FALSE(got[2].crc_ok);
}

TEST(DxlFastStatus, WrongLengthsOrPacketReturnFalseAndCallNothing) {
  const Bytes raw = from_hex(
      "FF FF FD 00 FE 19 00 55 00 03 A6 00 00 00 84 08 00 07 1F 08 00 00 "
      "16 CA 00 04 FF 03 00 00 D1 9E");
  std::vector<Slot> got;
  const std::array<std::uint16_t, 2> two{4, 4};
  const std::array<std::uint16_t, 3> longer{4, 4, 5};
  const std::array<std::uint16_t, 3> shorter{4, 4, 3};
  const std::array<std::uint16_t, 3> shifted{2, 4, 6};  // same total, so it walks: see below
  EXPECT_FALSE(slots_of(fast_packet(raw), two, got));
  EXPECT_TRUE(got.empty());
  EXPECT_FALSE(slots_of(fast_packet(raw), longer, got));
  EXPECT_TRUE(got.empty());
  EXPECT_FALSE(slots_of(fast_packet(raw), shorter, got));
  EXPECT_TRUE(got.empty());
  EXPECT_FALSE(slots_of(fast_packet(raw), {}, got));
  EXPECT_TRUE(got.empty());
  // The same total length with other boundaries walks, but the CRCs no longer line up.
  ASSERT_TRUE(slots_of(fast_packet(raw), shifted, got));
  EXPECT_FALSE(got[0].crc_ok);
  // Not from the broadcast ID, or not a status: false.
  Packet p = fast_packet(raw);
  p.id = 3;
  const std::array<std::uint16_t, 3> right{4, 4, 4};
  EXPECT_FALSE(slots_of(p, right, got));
  p = fast_packet(raw);
  p.instruction = 0x82;
  EXPECT_FALSE(slots_of(p, right, got));
  EXPECT_TRUE(got.empty());
}

// --- error bytes and registers ----------------------------------------------------------------

TEST(DxlProtocol, DecodeStatusErrorSplitsAlertAndNumber) {
  EXPECT_FALSE(decode_status_error(0x00).alert);
  EXPECT_TRUE(decode_status_error(0x00).ok());
  EXPECT_TRUE(decode_status_error(0x80).alert);
  EXPECT_TRUE(decode_status_error(0x80).ok());
  EXPECT_EQ(StatusError::kDataRange, decode_status_error(0x84).error);
  EXPECT_TRUE(decode_status_error(0x84).alert);
  EXPECT_EQ(StatusError::kAccess, decode_status_error(0x07).error);
  EXPECT_FALSE(decode_status_error(0x07).alert);
  EXPECT_EQ(9, static_cast<int>(decode_status_error(0x09).error));  // kept as it came
  for (unsigned e = 0; e <= 7; ++e) {
    for (const bool alert : {false, true}) {
      const std::uint8_t byte = encode_status_error(static_cast<StatusError>(e), alert);
      EXPECT_EQ(e | (alert ? 0x80U : 0U), byte);
      EXPECT_EQ(alert, decode_status_error(byte).alert);
      EXPECT_EQ(e, static_cast<unsigned>(decode_status_error(byte).error));
    }
  }
}

TEST(DxlProtocol, DescribeStatusError) {
  EXPECT_EQ("no error", describe_status_error(0x00));
  EXPECT_EQ("Result Fail", describe_status_error(0x01));
  EXPECT_EQ("Instruction Error", describe_status_error(0x02));
  EXPECT_EQ("CRC Error", describe_status_error(0x03));
  EXPECT_EQ("Data Range Error", describe_status_error(0x04));
  EXPECT_EQ("Data Length Error", describe_status_error(0x05));
  EXPECT_EQ("Data Limit Error", describe_status_error(0x06));
  EXPECT_EQ("Access Error", describe_status_error(0x07));
  EXPECT_EQ("alert (hardware error latched)", describe_status_error(0x80));
  EXPECT_EQ("alert (hardware error latched), Data Range Error", describe_status_error(0x84));
  EXPECT_EQ("unknown error 9", describe_status_error(0x09));
  EXPECT_EQ("alert (hardware error latched), unknown error 127", describe_status_error(0xFF));
}

TEST(DxlProtocol, DescribeHardwareError) {
  EXPECT_EQ("none", describe_hardware_error(0));
  EXPECT_EQ("input voltage", describe_hardware_error(hw_error::kInputVoltage));
  EXPECT_EQ("overheating, overload",
            describe_hardware_error(hw_error::kOverheating | hw_error::kOverload));
  EXPECT_EQ("input voltage, overheating, motor encoder, electrical shock, overload",
            describe_hardware_error(hw_error::kAll));
  EXPECT_EQ("bit 1", describe_hardware_error(0x02));
  EXPECT_EQ(
      "input voltage, bit 1, overheating, motor encoder, electrical shock, overload, bit 6, "
      "bit 7",
      describe_hardware_error(0xFF));
}

TEST(DxlProtocol, BaudRateRegister) {
  const std::array<std::uint32_t, 8> rates{9600,    57600,   115200,  1000000,
                                           2000000, 3000000, 4000000, 4500000};
  for (std::size_t i = 0; i < rates.size(); ++i) {
    const auto v = static_cast<std::uint8_t>(i);
    EXPECT_EQ(rates[i], baud_rate_from_register(v)) << "register " << i;
    EXPECT_EQ(v, baud_register_from_rate(rates[i])) << rates[i] << " bit/s";
  }
  EXPECT_EQ(0U, baud_rate_from_register(8));
  EXPECT_EQ(0U, baud_rate_from_register(255));
  EXPECT_EQ(0xFF, baud_register_from_rate(0));
  EXPECT_EQ(0xFF, baud_register_from_rate(1000001));
  EXPECT_EQ(0xFF, baud_register_from_rate(19200));
}

TEST(DxlProtocol, InstructionNames) {
  EXPECT_EQ("Ping", instruction_name(0x01));
  EXPECT_EQ("Fast Sync Read", instruction_name(0x8A));
  EXPECT_EQ("Status", instruction_name(0x55));
  EXPECT_TRUE(is_known_instruction(0x9A));
  EXPECT_FALSE(is_known_instruction(0x07));
  EXPECT_FALSE(is_known_instruction(0xFF));
}

TEST(DxlPacket, LittleEndianValueHelpers) {
  std::array<std::uint8_t, 4> b{};
  put_value(b, -1, 4);
  EXPECT_TRUE(same_bytes(from_hex("FF FF FF FF"), b));
  EXPECT_EQ(-1, get_value(b, 4, true));
  EXPECT_EQ(std::int64_t{0xFFFFFFFF}, get_value(b, 4, false));
  put_value(b, -300, 2);
  EXPECT_EQ(-300, get_value(b, 2, true));
  EXPECT_EQ(65536 - 300, get_value(b, 2, false));
  put_value(b, 0x80, 1);
  EXPECT_EQ(-128, get_value(b, 1, true));
  EXPECT_EQ(128, get_value(b, 1, false));
  put_u32(b, 0, 0x12345678);
  EXPECT_TRUE(same_bytes(from_hex("78 56 34 12"), b));
  EXPECT_EQ(0x12345678U, get_u32(b, 0));
  EXPECT_EQ(0x3456, get_u16(b, 1));
}

}  // namespace
}  // namespace armlab::dxl
