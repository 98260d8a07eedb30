// Incremental parser of a Dynamixel Protocol 2.0 byte stream (instructions or status).
//
// Bytes come in any split; complete packets whose CRC checks come out, de-stuffed. The
// parser resynchronises after garbage, truncated packets and bad CRCs: a header whose
// packet fails is abandoned one byte at a time, so a valid packet hidden behind a false
// header is still found. Each kind of loss is counted. No allocation after construction.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "armlab/dxl/crc.hpp"
#include "armlab/dxl/protocol.hpp"

namespace armlab::dxl {

// A parsed packet. Spans point into the parser and are valid until the next feed()/reset().
struct Packet {
  std::uint8_t id = 0;
  std::uint8_t instruction = 0;
  // Instruction parameters, or for a status packet the bytes after the error byte.
  std::span<const std::uint8_t> params;
  std::uint8_t error = 0;  // status only
  // The packet exactly as received (stuffed), header to CRC.
  std::span<const std::uint8_t> raw;

  [[nodiscard]] bool is_status() const noexcept {
    return instruction == static_cast<std::uint8_t>(Instruction::kStatus);
  }
};

struct ParserStats {
  std::uint64_t packets = 0;             // valid packets delivered
  std::uint64_t garbage_bytes = 0;       // bytes skipped while looking for a header
  std::uint64_t crc_errors = 0;          // packets whose CRC did not match
  std::uint64_t length_errors = 0;       // headers with an impossible LEN
  std::uint64_t stuffing_errors = 0;     // a stuffed FF FF FD not followed by FD
  std::uint64_t discarded_partials = 0;  // incomplete packets dropped by reset()
};

// What went wrong with a header that looked right; reported so a servo can answer a CRC
// error with a status packet, as the real firmware does.
struct RejectedPacket {
  std::uint8_t id;
  std::uint8_t instruction;
  enum class Reason : std::uint8_t { kCrc, kLength, kStuffing } reason;
};

class StreamParser {
 public:
  StreamParser() = default;

  // Feeds bytes; calls on_packet(const Packet&) for each valid packet and
  // on_reject(const RejectedPacket&) for each abandoned header, in stream order.
  template <typename OnPacket, typename OnReject>
  void feed(std::span<const std::uint8_t> bytes, OnPacket&& on_packet, OnReject&& on_reject);

  template <typename OnPacket>
  void feed(std::span<const std::uint8_t> bytes, OnPacket&& on_packet) {
    feed(bytes, on_packet, [](const RejectedPacket&) {});
  }

  // Drops a partial packet (e.g. after an inter-byte timeout). Counted when bytes were held.
  void reset() noexcept;
  // Bytes held while waiting for the rest of a packet.
  [[nodiscard]] std::size_t pending() const noexcept { return size_; }
  [[nodiscard]] const ParserStats& stats() const noexcept { return stats_; }

 private:
  enum class Step : std::uint8_t { kNeedMore, kPacket, kRejected, kGarbage };
  // Examines the buffer front; on kPacket fills packet_, on kRejected fills rejected_.
  Step step() noexcept;
  void consume(std::size_t n) noexcept;
  // step()'s parts: where the first header starts (or could, in bytes still to come); a
  // rejection counted in `counter`; INST..PARAMS into body_ (copied for a Fast Sync Read's
  // reply, de-stuffed otherwise), false on a stuffed FF FF FD without its extra FD.
  [[nodiscard]] std::size_t header_start() const noexcept;
  Step reject(RejectedPacket::Reason reason, std::uint64_t& counter) noexcept;
  [[nodiscard]] bool destuff_body(std::span<const std::uint8_t> stuffed, bool fast_reply,
                                  std::size_t& body_size) noexcept;

  static constexpr std::size_t kBufferSize = 2 * kMaxPacketSize;
  std::array<std::uint8_t, kBufferSize> buffer_{};
  std::size_t size_ = 0;
  std::array<std::uint8_t, kMaxPacketSize> body_{};  // de-stuffed INST..PARAMS
  Packet packet_{};
  RejectedPacket rejected_{};
  std::size_t packet_size_ = 0;  // bytes the front packet occupies once delivered
  ParserStats stats_{};
};

template <typename OnPacket, typename OnReject>
void StreamParser::feed(std::span<const std::uint8_t> bytes, OnPacket&& on_packet,
                        OnReject&& on_reject) {
  std::size_t offset = 0;
  while (offset < bytes.size()) {
    const std::size_t n = std::min(kBufferSize - size_, bytes.size() - offset);
    std::copy_n(bytes.begin() + static_cast<std::ptrdiff_t>(offset), n,
                buffer_.begin() + static_cast<std::ptrdiff_t>(size_));
    size_ += n;
    offset += n;
    for (;;) {
      const Step s = step();
      if (s == Step::kNeedMore) break;
      if (s == Step::kPacket) {
        on_packet(static_cast<const Packet&>(packet_));
        consume(packet_size_);
      } else if (s == Step::kRejected) {
        on_reject(static_cast<const RejectedPacket&>(rejected_));
        consume(1);
      }
    }
  }
}

// Walks the slots of a Fast Sync Read / Fast Bulk Read reply (a status packet from ID 0xFE,
// not stuffed) given every slot's data length in `lengths`, in the order the servos were
// asked. Calls on_slot(index, id, error, data, crc_ok) per slot. Returns false, and calls
// nothing, when the packet's size does not match those lengths.
template <typename OnSlot>
bool for_each_fast_slot(const Packet& packet, std::span<const std::uint16_t> lengths,
                        OnSlot&& on_slot) {
  constexpr std::size_t kFirstSlot = kPrefixSize + 1;  // after the 0x55
  std::size_t expected = kFirstSlot;
  for (const std::uint16_t len : lengths) expected += std::size_t{len} + 4;
  if (packet.id != kBroadcastId || !packet.is_status() || packet.raw.size() != expected) {
    return false;
  }
  std::size_t at = kFirstSlot;
  for (std::size_t i = 0; i < lengths.size(); ++i) {
    const std::size_t data_end = at + 2 + lengths[i];
    const std::uint16_t crc = crc16(packet.raw.first(data_end));
    const std::uint16_t sent =
        static_cast<std::uint16_t>(packet.raw[data_end] | (packet.raw[data_end + 1] << 8));
    on_slot(i, packet.raw[at + 1], packet.raw[at], packet.raw.subspan(at + 2, lengths[i]),
            crc == sent);
    at = data_end + 2;
  }
  return true;
}

}  // namespace armlab::dxl
