// Unit tests of the incremental Protocol 2.0 stream parser: the random garbage acceptance
// test, partial packets, reset(), and each kind of rejected header.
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

std::string describe(const Parsed& p) {
  std::ostringstream s;
  s << "id " << int{p.id} << " inst 0x" << std::hex << int{p.instruction} << " err 0x"
    << int{p.error} << std::dec << " params (" << p.params.size() << ") " << hex(p.params)
    << "\n      raw " << hex(p.raw);
  return s.str();
}

// Feeds a parser and records everything it reports.
struct Collector {
  StreamParser parser;
  std::vector<Parsed> packets;
  std::vector<RejectedPacket> rejects;

  void feed(std::span<const std::uint8_t> bytes) {
    parser.feed(
        bytes, [&](const Packet& p) { packets.push_back(copy_of(p)); },
        [&](const RejectedPacket& r) { rejects.push_back(r); });
  }
};

// --- the acceptance test ------------------------------------------------------------------------

// Raise for a soak run (or set ARMLAB_RANDOM_CASES); ARMLAB_RANDOM_SEED picks another seed.
constexpr std::uint32_t kGarbageBuffers = 10000;
constexpr std::uint32_t kDefaultSeed = 550;

Bytes random_bytes(std::mt19937& rng, std::size_t max_len) {
  Bytes b(rng() % (max_len + 1));
  for (auto& x : b) x = static_cast<std::uint8_t>(rng());
  return b;
}

// Parameters, often with FF FF FD runs that need stuffing.
Bytes random_params(std::mt19937& rng, std::size_t max_len) {
  Bytes p = random_bytes(rng, max_len);
  if (rng() % 2 == 0) {
    static const std::array<Bytes, 3> kRuns{Bytes{0xFF, 0xFF, 0xFD}, Bytes{0xFF, 0xFF, 0xFD, 0xFD},
                                            Bytes{0xFF, 0xFF, 0xFD, 0x00}};
    const auto runs = 1 + rng() % 3;
    for (unsigned i = 0; i < runs; ++i) {
      const Bytes& run = kRuns[rng() % kRuns.size()];
      const auto at = static_cast<std::ptrdiff_t>(rng() % (p.size() + 1));
      p.insert(p.begin() + at, run.begin(), run.end());
    }
  }
  return p;
}

constexpr std::array<Instruction, 15> kInstructions{
    Instruction::kPing,     Instruction::kRead,      Instruction::kWrite,
    Instruction::kRegWrite, Instruction::kAction,    Instruction::kFactoryReset,
    Instruction::kReboot,   Instruction::kClear,     Instruction::kControlTableBackup,
    Instruction::kSyncRead, Instruction::kSyncWrite, Instruction::kFastSyncRead,
    Instruction::kBulkRead, Instruction::kBulkWrite, Instruction::kFastBulkRead};

// A random valid packet and what the parser must deliver for it.
Parsed random_valid_packet(std::mt19937& rng) {
  Parsed p;
  const auto kind = rng() % 10;
  if (kind < 5) {  // instruction
    p.id = rng() % 8 == 0 ? kBroadcastId : static_cast<std::uint8_t>(rng() % 253);
    p.instruction = static_cast<std::uint8_t>(kInstructions[rng() % kInstructions.size()]);
    p.params = random_params(rng, 40);
    p.raw = encoded([&](auto out) { return encode_packet(p.id, p.instruction, p.params, out); });
  } else if (kind < 9) {  // status from one servo
    p.id = static_cast<std::uint8_t>(rng() % 253);
    p.instruction = 0x55;
    p.error = static_cast<std::uint8_t>(rng() % 4 == 0 ? rng() : 0);
    p.params = random_params(rng, 40);
    p.raw = encoded([&](auto out) { return encode_status(p.id, p.error, p.params, out); });
  } else {  // a Fast Sync Read reply: delivered raw, parameters include the slot CRCs
    std::array<Bytes, 4> data;
    std::array<FastSlot, 4> slots{};
    const std::size_t n = 1 + rng() % 4;
    const std::size_t len = 1 + rng() % 6;
    for (std::size_t i = 0; i < n; ++i) {
      data[i] = random_params(rng, len);
      data[i].resize(len, 0xFF);
      slots[i] =
          FastSlot{static_cast<std::uint8_t>(1 + i), static_cast<std::uint8_t>(rng() % 2), data[i]};
    }
    p.raw = encoded([&](auto out) {
      return encode_fast_status(std::span<const FastSlot>(slots.data(), n), out);
    });
    p.id = kBroadcastId;
    p.instruction = 0x55;
    p.error = p.raw[8];
    p.params.assign(p.raw.begin() + 9, p.raw.end() - 2);
  }
  return p;
}

// A garbage buffer. `crc_valid_at_start` marks the one kind whose CRC checks on purpose (a
// packet that is rejected for its missing byte stuffing).
struct Garbage {
  Bytes bytes;
  bool crc_valid_at_start = false;
};

Garbage random_garbage(std::mt19937& rng) {
  switch (rng() % 7) {
    case 0:
    case 1:
      return {random_bytes(rng, 64)};
    case 2: {  // a header fragment followed by junk
      static const std::array<Bytes, 4> kFragments{
          Bytes{0xFF}, Bytes{0xFF, 0xFF}, Bytes{0xFF, 0xFF, 0xFD}, Bytes{0xFF, 0xFF, 0xFD, 0x00}};
      Bytes g = kFragments[rng() % kFragments.size()];
      const Bytes junk = random_bytes(rng, 60);
      g.insert(g.end(), junk.begin(), junk.end());
      return {g};
    }
    case 3: {  // a valid packet cut short
      Bytes g = random_valid_packet(rng).raw;
      g.resize(1 + rng() % (g.size() - 1));
      return {g};
    }
    case 4: {  // a valid packet with one byte changed (past the header)
      Bytes g = random_valid_packet(rng).raw;
      const std::size_t at = 4 + rng() % (g.size() - 4);
      g[at] = static_cast<std::uint8_t>(g[at] ^ (1 + rng() % 255));
      return {g};
    }
    case 5: {  // a header with an impossible LEN: < 3 or beyond the largest packet
      Bytes g{0xFF, 0xFF, 0xFD, 0x00, static_cast<std::uint8_t>(rng() % 253)};
      const std::uint16_t len = rng() % 2 == 0 ? static_cast<std::uint16_t>(rng() % 3)
                                               : static_cast<std::uint16_t>(1018 + rng() % 64000);
      g.push_back(static_cast<std::uint8_t>(len & 0xFF));
      g.push_back(static_cast<std::uint8_t>(len >> 8));
      const Bytes junk = random_bytes(rng, 16);
      g.insert(g.end(), junk.begin(), junk.end());
      return {g};
    }
    default: {  // FF FF FD without the stuffed FD, under a CRC that checks
      Bytes body = random_bytes(rng, 20);
      const Bytes bad{0xFF, 0xFF, 0xFD, static_cast<std::uint8_t>(rng() % 0xFD)};
      body.insert(body.begin() + static_cast<std::ptrdiff_t>(rng() % (body.size() + 1)),
                  bad.begin(), bad.end());
      const auto len = static_cast<std::uint16_t>(1 + body.size() + 2);
      Bytes g{0xFF,
              0xFF,
              0xFD,
              0x00,
              static_cast<std::uint8_t>(rng() % 253),
              static_cast<std::uint8_t>(len & 0xFF),
              static_cast<std::uint8_t>(len >> 8),
              static_cast<std::uint8_t>(kInstructions[rng() % kInstructions.size()])};
      g.insert(g.end(), body.begin(), body.end());
      return {with_crc(g), true};
    }
  }
}

// Whether a header at `at` has a possible LEN and a CRC that checks: a packet the parser
// would (rightly) deliver if its scan reached it. Random garbage makes one now and then (the
// CRC has 16 bits; a packet cut one byte short and followed by the byte it lost is simply
// that packet again); the generator replaces such garbage, so that "nothing else" holds.
bool crc_checks_at(std::span<const std::uint8_t> s, std::size_t at) {
  if (at + kPrefixSize > s.size() || s[at] != 0xFF || s[at + 1] != 0xFF || s[at + 2] != 0xFD ||
      s[at + 3] != 0x00) {
    return false;
  }
  const std::size_t len = get_u16(s, at + 5);
  if (len < 3 || kPrefixSize + len > kMaxPacketSize || at + kPrefixSize + len > s.size()) {
    return false;
  }
  return crc16(s.subspan(at, kPrefixSize + len - 2)) == get_u16(s, at + kPrefixSize + len - 2);
}

TEST(DxlParserAcceptance, RandomGarbageInterleavedWithValidPacketsInRandomSplits) {
  const std::uint32_t seed = env_or("ARMLAB_RANDOM_SEED", kDefaultSeed);
  const std::uint32_t buffers = env_or("ARMLAB_RANDOM_CASES", kGarbageBuffers);
  std::mt19937 rng(seed);

  // Given garbage buffers, each followed by 0..2 valid packets
  std::vector<Garbage> garbage(buffers);
  std::vector<std::vector<Parsed>> valid(buffers);
  std::vector<Parsed> expected;
  std::size_t needing_stuffing = 0;
  for (std::uint32_t i = 0; i < buffers; ++i) {
    garbage[i] = random_garbage(rng);
    const auto n = rng() % 3;
    for (unsigned k = 0; k < n; ++k) {
      Parsed p = random_valid_packet(rng);
      if (p.raw.size() > p.params.size() + (p.instruction == 0x55 ? 11U : 10U)) ++needing_stuffing;
      valid[i].push_back(p);
      expected.push_back(std::move(p));
    }
  }
  ASSERT_GT(needing_stuffing, expected.size() / 10);
  // ... and no garbage that happens to hold a packet whose CRC checks (see crc_checks_at)
  Bytes stream;
  std::vector<std::size_t> garbage_at(buffers);
  std::size_t replaced = 0;
  for (;;) {
    stream.clear();
    for (std::uint32_t i = 0; i < buffers; ++i) {
      garbage_at[i] = stream.size();
      stream.insert(stream.end(), garbage[i].bytes.begin(), garbage[i].bytes.end());
      for (const Parsed& p : valid[i]) stream.insert(stream.end(), p.raw.begin(), p.raw.end());
    }
    // A false header waits for up to a whole packet (1 KiB) before its CRC fails; this tail
    // lets the last ones complete, fail and release the valid packets behind them.
    stream.insert(stream.end(), kMaxPacketSize + 16, 0x00);
    std::size_t accident = buffers;
    for (std::uint32_t i = 0; i < buffers && accident == buffers; ++i) {
      for (std::size_t k = garbage[i].crc_valid_at_start ? 1 : 0; k < garbage[i].bytes.size();
           ++k) {
        if (crc_checks_at(stream, garbage_at[i] + k)) {
          accident = i;
          break;
        }
      }
    }
    if (accident == buffers) break;
    garbage[accident] = random_garbage(rng);
    ASSERT_LT(++replaced, 1000U) << "seed " << seed;
  }

  // When it is fed in random pieces: single bytes, small chunks and large chunks
  Collector c;
  std::size_t at = 0;
  while (at < stream.size()) {
    const auto mode = rng() % 10;
    std::size_t n = mode < 3 ? std::size_t{1} : mode < 8 ? 1 + rng() % 32 : 1 + rng() % 4096;
    n = std::min(n, stream.size() - at);
    c.feed(std::span(stream).subspan(at, n));
    at += n;
  }

  // Then every valid packet comes out, in order, unchanged, and nothing else does
  const std::string context = "seed " + std::to_string(seed) + ", " + std::to_string(buffers) +
                              " garbage buffers (" + std::to_string(replaced) + " replaced)";
  EXPECT_EQ(expected.size(), c.packets.size()) << context;
  std::size_t mismatches = 0;
  for (std::size_t i = 0; i < std::min(expected.size(), c.packets.size()) && mismatches < 5; ++i) {
    if (!(expected[i] == c.packets[i])) {
      ++mismatches;
      ADD_FAILURE() << context << ", packet " << i << " of " << expected.size() << "\n  expected "
                    << describe(expected[i]) << "\n  got      " << describe(c.packets[i]);
    }
  }
  EXPECT_EQ(0U, mismatches) << context;
  const ParserStats& s = c.parser.stats();
  EXPECT_EQ(expected.size(), s.packets) << context;
  EXPECT_EQ(0U, c.parser.pending()) << context;
  // And the losses were counted: skipped garbage, failed CRCs, impossible LENs, bad stuffing.
  EXPECT_GT(s.garbage_bytes, 0U) << context;
  EXPECT_GT(s.crc_errors, 0U) << context;
  EXPECT_GT(s.length_errors, 0U) << context;
  EXPECT_GT(s.stuffing_errors, 0U) << context;
  EXPECT_EQ(c.rejects.size(), s.crc_errors + s.length_errors + s.stuffing_errors) << context;
  EXPECT_EQ(0U, s.discarded_partials) << context;
}

// --- partial packets and reset() -----------------------------------------------------------------

TEST(DxlParser, PacketSplitAtEveryOffsetArrivesOnce) {
  // Given the e-manual Sync Write packet
  const Bytes packet =
      from_hex("FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87");
  for (std::size_t cut = 1; cut < packet.size(); ++cut) {
    // When it arrives in two feeds split at `cut`
    Collector c;
    c.feed(std::span(packet).first(cut));
    // Then nothing comes out of the first part, which is held
    EXPECT_TRUE(c.packets.empty()) << "cut " << cut;
    EXPECT_EQ(cut, c.parser.pending()) << "cut " << cut;
    c.feed(std::span(packet).subspan(cut));
    // And the packet comes out once the rest arrives
    ASSERT_EQ(1U, c.packets.size()) << "cut " << cut;
    EXPECT_TRUE(same_bytes(packet, c.packets[0].raw)) << "cut " << cut;
    EXPECT_EQ(0U, c.parser.pending());
    EXPECT_EQ(0U, c.parser.stats().garbage_bytes) << "cut " << cut;
  }
}

TEST(DxlParser, ByteByByteAndBackToBack) {
  const Bytes ping = from_hex("FF FF FD 00 01 03 00 01 19 4E");
  const Bytes status = from_hex("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D");
  Bytes stream = ping;
  stream.insert(stream.end(), status.begin(), status.end());
  stream.insert(stream.end(), ping.begin(), ping.end());
  Collector c;
  for (const std::uint8_t b : stream) c.feed(std::span(&b, 1));
  ASSERT_EQ(3U, c.packets.size());
  EXPECT_EQ(0x01, c.packets[0].instruction);
  EXPECT_EQ(0x55, c.packets[1].instruction);
  EXPECT_TRUE(same_bytes(from_hex("06 04 26"), c.packets[1].params));
  EXPECT_EQ(0x01, c.packets[2].instruction);
  // And all three in one feed give the same
  Collector once;
  once.feed(stream);
  EXPECT_EQ(c.packets, once.packets);
}

TEST(DxlParser, OneFeedLargerThanTheInternalBuffer) {
  // Given 400 packets (well over the parser's 2 KiB buffer) in one feed
  Bytes stream;
  std::vector<Bytes> raws;
  for (std::uint8_t i = 0; i < 200; ++i) {
    std::array<std::uint8_t, 4> value{};
    put_u32(value, 0, 0x00FDFFFFU | (std::uint32_t{i} << 24));  // FF FF FD i: stuffed
    raws.push_back(encoded([&](auto out) { return encode_write(i, 116, value, out); }));
    raws.push_back(encoded([&](auto out) { return encode_status(i, 0, value, out); }));
  }
  for (const Bytes& r : raws) stream.insert(stream.end(), r.begin(), r.end());
  ASSERT_GT(stream.size(), 4096U);
  Collector c;
  c.feed(stream);
  ASSERT_EQ(raws.size(), c.packets.size());
  for (std::size_t i = 0; i < raws.size(); ++i) {
    EXPECT_TRUE(same_bytes(raws[i], c.packets[i].raw)) << "packet " << i;
  }
}

TEST(DxlParser, ResetDropsAPartialPacketAndCountsIt) {
  const Bytes write = from_hex("FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89");
  const Bytes ping = from_hex("FF FF FD 00 01 03 00 01 19 4E");
  Collector c;
  // Given nothing held, reset() counts nothing
  c.parser.reset();
  EXPECT_EQ(0U, c.parser.stats().discarded_partials);
  // Given the first 9 bytes of a Write (e.g. an inter-byte timeout followed)
  c.feed(std::span(write).first(9));
  EXPECT_EQ(9U, c.parser.pending());
  // When the parser is reset
  c.parser.reset();
  // Then the partial is dropped and counted
  EXPECT_EQ(0U, c.parser.pending());
  EXPECT_EQ(1U, c.parser.stats().discarded_partials);
  // And the rest of the Write is garbage, while a following Ping still arrives
  c.feed(std::span(write).subspan(9));
  c.feed(ping);
  ASSERT_EQ(1U, c.packets.size());
  EXPECT_EQ(0x01, c.packets[0].instruction);
  EXPECT_EQ(write.size() - 9, c.parser.stats().garbage_bytes);
  EXPECT_EQ(1U, c.parser.stats().packets);
}

// --- rejected headers
// -----------------------------------------------------------------------------

TEST(DxlParser, BadCrcIsCountedAndReportedWithTheId) {
  // Given a Read from ID 5 with a wrong CRC, followed by a good Ping
  Bytes read = encoded([](auto out) { return encode_read(5, 132, 4, out); });
  read[read.size() - 2] ^= 0x01;
  const Bytes ping = from_hex("FF FF FD 00 01 03 00 01 19 4E");
  Bytes stream = read;
  stream.insert(stream.end(), ping.begin(), ping.end());
  // When fed
  Collector c;
  c.feed(stream);
  // Then the Read is rejected for its CRC, naming ID and instruction
  ASSERT_EQ(1U, c.rejects.size());
  EXPECT_EQ(5, c.rejects[0].id);
  EXPECT_EQ(0x02, c.rejects[0].instruction);
  EXPECT_EQ(RejectedPacket::Reason::kCrc, c.rejects[0].reason);
  EXPECT_EQ(1U, c.parser.stats().crc_errors);
  // And the rest of it is skipped as garbage, and the Ping arrives
  EXPECT_EQ(read.size() - 1, c.parser.stats().garbage_bytes);
  ASSERT_EQ(1U, c.packets.size());
  EXPECT_TRUE(same_bytes(ping, c.packets[0].raw));
}

TEST(DxlParser, LengthBelowThreeIsALengthError) {
  const Bytes ping = from_hex("FF FF FD 00 01 03 00 01 19 4E");
  for (const std::uint8_t len : std::array<std::uint8_t, 3>{0, 1, 2}) {
    // Given a header with LEN < 3 (no room for instruction and CRC), then a Ping
    Bytes stream{0xFF, 0xFF, 0xFD, 0x00, 0x07, len, 0x00};
    stream.insert(stream.end(), ping.begin(), ping.end());
    Collector c;
    c.feed(stream);
    // Then it is rejected at once as a length error for ID 7, and the Ping still arrives
    ASSERT_EQ(1U, c.rejects.size()) << "LEN " << int{len};
    EXPECT_EQ(7, c.rejects[0].id);
    EXPECT_EQ(RejectedPacket::Reason::kLength, c.rejects[0].reason);
    EXPECT_EQ(1U, c.parser.stats().length_errors);
    ASSERT_EQ(1U, c.packets.size()) << "LEN " << int{len};
    EXPECT_TRUE(same_bytes(ping, c.packets[0].raw));
  }
}

TEST(DxlParser, LengthBeyondTheLargestPacketIsALengthError) {
  const Bytes ping = from_hex("FF FF FD 00 01 03 00 01 19 4E");
  constexpr std::uint16_t kLargestLen = kMaxPacketSize - kPrefixSize;  // 1017
  for (const std::uint16_t len : {static_cast<std::uint16_t>(kLargestLen + 1),
                                  std::uint16_t{0x1000}, std::uint16_t{0xFFFF}}) {
    Bytes stream{0xFF,
                 0xFF,
                 0xFD,
                 0x00,
                 0x09,
                 static_cast<std::uint8_t>(len & 0xFF),
                 static_cast<std::uint8_t>(len >> 8)};
    stream.insert(stream.end(), ping.begin(), ping.end());
    Collector c;
    c.feed(stream);
    ASSERT_EQ(1U, c.rejects.size()) << "LEN " << len;
    EXPECT_EQ(9, c.rejects[0].id);
    EXPECT_EQ(RejectedPacket::Reason::kLength, c.rejects[0].reason);
    EXPECT_EQ(1U, c.parser.stats().length_errors);
    ASSERT_EQ(1U, c.packets.size()) << "LEN " << len;
  }
  // The largest LEN is possible: the parser waits for the rest instead of rejecting.
  Collector c;
  const Bytes header{0xFF, 0xFF, 0xFD, 0x00, 0x09, kLargestLen & 0xFF, kLargestLen >> 8, 0x03};
  c.feed(header);
  EXPECT_TRUE(c.rejects.empty());
  EXPECT_EQ(header.size(), c.parser.pending());
}

TEST(DxlParser, StatusWithoutErrorByteIsALengthError) {
  // Given a status packet with LEN 3 (0x55 and CRC only) and a valid CRC
  const Bytes bad = encoded([](auto out) { return encode_packet(4, 0x55, {}, out); });
  ASSERT_EQ(10U, bad.size());
  Collector c;
  c.feed(bad);
  // Then it is rejected for its length
  EXPECT_TRUE(c.packets.empty());
  ASSERT_EQ(1U, c.rejects.size());
  EXPECT_EQ(4, c.rejects[0].id);
  EXPECT_EQ(0x55, c.rejects[0].instruction);
  EXPECT_EQ(RejectedPacket::Reason::kLength, c.rejects[0].reason);
  EXPECT_EQ(1U, c.parser.stats().length_errors);
}

TEST(DxlParser, UnstuffedHeaderPatternWithValidCrcIsAStuffingError) {
  // Given packets whose bodies hold FF FF FD without the stuffed FD, with a CRC that checks
  // (computed independently): in the middle, and at the very end of the parameters
  const Bytes middle = from_hex("FF FF FD 00 01 09 00 03 74 00 FF FF FD 01 CC 87");
  ASSERT_EQ(crc16(std::span(middle).first(middle.size() - 2)), get_u16(middle, middle.size() - 2));
  const Bytes end = with_crc(from_hex("FF FF FD 00 02 08 00 03 74 00 FF FF FD"));
  const Bytes ping = from_hex("FF FF FD 00 01 03 00 01 19 4E");
  for (const Bytes* bad : {&middle, &end}) {
    Bytes stream = *bad;
    stream.insert(stream.end(), ping.begin(), ping.end());
    Collector c;
    c.feed(stream);
    // Then each is rejected as a stuffing error, and the Ping after it arrives
    ASSERT_EQ(1U, c.rejects.size()) << hex(*bad);
    EXPECT_EQ((*bad)[4], c.rejects[0].id);
    EXPECT_EQ(0x03, c.rejects[0].instruction);
    EXPECT_EQ(RejectedPacket::Reason::kStuffing, c.rejects[0].reason);
    EXPECT_EQ(1U, c.parser.stats().stuffing_errors);
    EXPECT_EQ(0U, c.parser.stats().crc_errors);
    ASSERT_EQ(1U, c.packets.size()) << hex(*bad);
    EXPECT_TRUE(same_bytes(ping, c.packets[0].raw));
  }
}

TEST(DxlParser, StuffedPacketIsDeliveredDestuffedWithRawStuffed) {
  const Bytes packet = from_hex("FF FF FD 00 01 0A 00 03 74 00 FF FF FD FD 00 21 E7");
  Collector c;
  c.feed(packet);
  ASSERT_EQ(1U, c.packets.size());
  EXPECT_TRUE(same_bytes(from_hex("74 00 FF FF FD 00"), c.packets[0].params));
  EXPECT_TRUE(same_bytes(packet, c.packets[0].raw));
  EXPECT_EQ(0U, c.parser.stats().stuffing_errors);
}

TEST(DxlParser, FastSyncReadStatusIsDeliveredRawWithoutDestuffing) {
  // Given the e-manual Fast Sync Read reply (ID 0xFE, 0x55, three slots)
  const Bytes reply = from_hex(
      "FF FF FD 00 FE 19 00 55 00 03 A6 00 00 00 84 08 00 07 1F 08 00 00 "
      "16 CA 00 04 FF 03 00 00 D1 9E");
  Collector c;
  c.feed(reply);
  ASSERT_EQ(1U, c.packets.size());
  const Parsed& p = c.packets[0];
  // Then it comes out as one status from 0xFE whose parameters are the slots as sent
  EXPECT_EQ(kBroadcastId, p.id);
  EXPECT_EQ(0x55, p.instruction);
  EXPECT_EQ(0x00, p.error);  // the first slot's error byte
  EXPECT_TRUE(same_bytes(std::span(reply).subspan(9, reply.size() - 11), p.params));
  EXPECT_TRUE(same_bytes(reply, p.raw));
  // And for_each_fast_slot reads 166, 2079 and 1023 from IDs 3, 7 and 4
  Packet packet;
  packet.id = p.id;
  packet.instruction = p.instruction;
  packet.raw = p.raw;
  const std::array<std::uint16_t, 3> lengths{4, 4, 4};
  std::vector<std::pair<int, std::uint32_t>> values;
  ASSERT_TRUE(for_each_fast_slot(packet, lengths,
                                 [&](std::size_t, std::uint8_t id, std::uint8_t error,
                                     std::span<const std::uint8_t> data, bool crc_ok) {
                                   EXPECT_EQ(0, error);
                                   EXPECT_TRUE(crc_ok) << "id " << int{id};
                                   values.emplace_back(id, get_u32(data, 0));
                                 }));
  const std::vector<std::pair<int, std::uint32_t>> want{{3, 166U}, {7, 2079U}, {4, 1023U}};
  EXPECT_EQ(want, values);
}

TEST(DxlParser, FastReplyDataWithHeaderPatternsIsNotDestuffed) {
  // Given a Fast reply whose data holds FF FF FD 00 and FF FF FD FD (never stuffed there)
  const Bytes a = from_hex("FF FF FD 00");
  const Bytes b = from_hex("FF FF FD FD");
  const std::array<FastSlot, 2> slots{FastSlot{1, 0, a}, FastSlot{2, 0, b}};
  const Bytes reply = encoded([&](auto out) { return encode_fast_status(slots, out); });
  ASSERT_EQ(24U, reply.size());
  Collector c;
  c.feed(reply);
  // Then it is delivered without a stuffing error and with every byte kept
  ASSERT_EQ(1U, c.packets.size());
  EXPECT_EQ(0U, c.parser.stats().stuffing_errors);
  EXPECT_TRUE(same_bytes(reply, c.packets[0].raw));
  EXPECT_TRUE(same_bytes(std::span(reply).subspan(9, 13), c.packets[0].params));
  // While the same bytes from a servo ID (a normal status) do get checked: FF FF FD 00 there
  // is a stuffing error.
  Bytes normal = reply;
  normal[4] = 0x01;
  normal.resize(normal.size() - 2);
  normal = with_crc(normal);
  Collector n;
  n.feed(normal);
  EXPECT_TRUE(n.packets.empty());
  EXPECT_EQ(1U, n.parser.stats().stuffing_errors);
}

TEST(DxlParser, GarbageWithoutHeaderIsSkippedAndCounted) {
  // Given bytes holding no FF at all
  Bytes junk(500);
  for (std::size_t i = 0; i < junk.size(); ++i) junk[i] = static_cast<std::uint8_t>(i % 0xFF);
  Collector c;
  c.feed(junk);
  EXPECT_TRUE(c.packets.empty());
  EXPECT_TRUE(c.rejects.empty());
  EXPECT_EQ(junk.size(), c.parser.stats().garbage_bytes);
  EXPECT_EQ(0U, c.parser.pending());
  // A trailing header fragment is held, not counted, until the next bytes decide.
  const Bytes fragment{0xFF, 0xFF, 0xFD};
  c.feed(fragment);
  EXPECT_EQ(3U, c.parser.pending());
  EXPECT_EQ(junk.size(), c.parser.stats().garbage_bytes);
  c.feed(from_hex("00 01 03 00 01 19 4E"));  // completes a Ping
  ASSERT_EQ(1U, c.packets.size());
  EXPECT_EQ(1, c.packets[0].id);
}

TEST(DxlParser, ValidPacketBehindAFalseHeaderIsFound) {
  // Given a false header claiming 40 bytes, directly followed by a real Ping
  const Bytes ping = from_hex("FF FF FD 00 01 03 00 01 19 4E");
  Bytes stream{0xFF, 0xFF, 0xFD, 0x00, 0x03, 40, 0x00};
  stream.insert(stream.end(), ping.begin(), ping.end());
  Collector c;
  c.feed(stream);
  // Then the parser waits for the false packet's bytes
  EXPECT_TRUE(c.packets.empty());
  EXPECT_EQ(stream.size(), c.parser.pending());
  // When enough bytes follow for its CRC to fail
  const Bytes filler(40, 0x00);
  c.feed(filler);
  // Then it is rejected and the Ping inside its window is still found
  ASSERT_EQ(1U, c.rejects.size());
  EXPECT_EQ(RejectedPacket::Reason::kCrc, c.rejects[0].reason);
  EXPECT_EQ(3, c.rejects[0].id);
  ASSERT_EQ(1U, c.packets.size());
  EXPECT_TRUE(same_bytes(ping, c.packets[0].raw));
}

}  // namespace
}  // namespace armlab::dxl
