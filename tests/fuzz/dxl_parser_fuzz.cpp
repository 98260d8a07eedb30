// The Dynamixel stream parser on any bytes in any split: every packet it delivers has a
// good CRC, its fields agree with its raw bytes and re-encodes to them; the Fast-reply slot
// walker and the error-byte decoders take whatever the packets hold.
#include <fuzzer/FuzzedDataProvider.h>

#include <array>
#include <vector>

#include "armlab/dxl/packet.hpp"
#include "armlab/dxl/parser.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace armlab::dxl;

void check_packet(const Packet& p, std::span<const std::uint16_t> slot_lengths) {
  const std::size_t n = p.raw.size();
  ARMLAB_FUZZ_CHECK(n >= kPrefixSize + 3 && n <= kMaxPacketSize, "raw size %zu", n);
  ARMLAB_FUZZ_CHECK(get_u16(p.raw, 5) + kPrefixSize == n, "LEN %u, raw size %zu",
                    unsigned{get_u16(p.raw, 5)}, n);
  ARMLAB_FUZZ_CHECK(crc16(p.raw.first(n - 2)) == get_u16(p.raw, n - 2), "CRC of %zu bytes", n);
  ARMLAB_FUZZ_CHECK(p.id == p.raw[4] && p.instruction == p.raw[kPrefixSize], "id %u inst %u",
                    unsigned{p.id}, unsigned{p.instruction});
  const bool fast = p.id == kBroadcastId && p.is_status();
  if (!fast) {
    // A stuffed packet re-encodes to its own bytes.
    std::vector<std::uint8_t> body;
    if (p.is_status()) body.push_back(p.error);
    body.insert(body.end(), p.params.begin(), p.params.end());
    std::array<std::uint8_t, kMaxPacketSize> again{};
    const std::size_t m = encode_packet(p.id, p.instruction, body, again);
    ARMLAB_FUZZ_CHECK(m == n && std::equal(p.raw.begin(), p.raw.end(), again.begin()),
                      "re-encoded %zu bytes, received %zu", m, n);
  }
  std::size_t slots = 0;
  const bool shaped =
      for_each_fast_slot(p, slot_lengths,
                         [&](std::size_t i, std::uint8_t, std::uint8_t error,
                             std::span<const std::uint8_t> data, bool) {
                           ARMLAB_FUZZ_CHECK(i == slots && data.size() == slot_lengths[i],
                                             "slot %zu of %zu bytes", i, data.size());
                           (void)describe_status_error(error);
                           ++slots;
                         });
  ARMLAB_FUZZ_CHECK(shaped ? slots == slot_lengths.size() : slots == 0, "%zu slots walked", slots);
  (void)describe_status_error(p.error);
  (void)instruction_name(p.instruction);
  if (!p.params.empty()) (void)describe_hardware_error(p.params[0]);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  // The slot lengths a Fast reply is walked with (as the controller asks for them).
  std::array<std::uint16_t, 8> lengths{};
  const std::size_t slot_count = in.ConsumeIntegralInRange<std::size_t>(0, lengths.size());
  for (std::size_t i = 0; i < slot_count; ++i)
    lengths[i] = in.ConsumeIntegralInRange<std::uint16_t>(0, 16);
  const std::span<const std::uint16_t> slot_lengths(lengths.data(), slot_count);
  StreamParser parser;
  std::uint64_t delivered = 0;
  while (in.remaining_bytes() > 0) {
    const auto chunk =
        in.ConsumeBytes<std::uint8_t>(in.ConsumeIntegralInRange<std::size_t>(1, 300));
    parser.feed(
        chunk,
        [&](const Packet& p) {
          ++delivered;
          check_packet(p, slot_lengths);
        },
        [](const RejectedPacket& r) {
          ARMLAB_FUZZ_CHECK(r.reason == RejectedPacket::Reason::kCrc ||
                                r.reason == RejectedPacket::Reason::kLength ||
                                r.reason == RejectedPacket::Reason::kStuffing,
                            "reason %u", static_cast<unsigned>(r.reason));
        });
    ARMLAB_FUZZ_CHECK(parser.pending() <= 2 * kMaxPacketSize, "%zu bytes held", parser.pending());
    if (in.ConsumeIntegralInRange(0, 15) == 0) parser.reset();
  }
  ARMLAB_FUZZ_CHECK(parser.stats().packets == delivered, "stats %llu, delivered %llu",
                    static_cast<unsigned long long>(parser.stats().packets),
                    static_cast<unsigned long long>(delivered));
  return 0;
}
