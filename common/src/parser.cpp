#include "armlab/dxl/parser.hpp"

#include <cstring>

#include "armlab/dxl/packet.hpp"

namespace armlab::dxl {

namespace {
constexpr std::array<std::uint8_t, 4> kHeader{kHeader0, kHeader1, kHeader2, kReserved};
}

void StreamParser::reset() noexcept {
  if (size_ > 0) ++stats_.discarded_partials;
  size_ = 0;
}

void StreamParser::consume(std::size_t n) noexcept {
  if (n >= size_) {
    size_ = 0;
    return;
  }
  std::memmove(buffer_.data(), buffer_.data() + n, size_ - n);
  size_ -= n;
}

std::size_t StreamParser::header_start() const noexcept {
  std::size_t start = 0;
  for (; start < size_; ++start) {
    std::size_t k = 0;
    while (k < kHeader.size() && start + k < size_ && buffer_[start + k] == kHeader[k]) ++k;
    if (k == kHeader.size() || start + k == size_) break;
  }
  return start;
}

StreamParser::Step StreamParser::reject(RejectedPacket::Reason reason,
                                        std::uint64_t& counter) noexcept {
  ++counter;
  rejected_.reason = reason;
  return Step::kRejected;
}

bool StreamParser::destuff_body(std::span<const std::uint8_t> stuffed, bool fast_reply,
                                std::size_t& body_size) noexcept {
  if (fast_reply) {  // a Fast Sync Read's reply is not stuffed
    std::copy(stuffed.begin(), stuffed.end(), body_.begin());
    body_size = stuffed.size();
    return true;
  }
  // A stuffed stream never holds FF FF FD without the extra FD.
  for (std::size_t i = 2; i < stuffed.size(); ++i) {
    const bool ff_ff_fd = stuffed[i] == 0xFD && stuffed[i - 1] == 0xFF && stuffed[i - 2] == 0xFF;
    if (ff_ff_fd && (i + 1 >= stuffed.size() || stuffed[i + 1] != 0xFD)) return false;
    if (ff_ff_fd) ++i;
  }
  body_size = destuff(stuffed, body_);
  return true;
}

StreamParser::Step StreamParser::step() noexcept {
  if (size_ == 0) return Step::kNeedMore;
  // Skip to the first position where a header starts, or could start in the bytes to come.
  if (const std::size_t start = header_start(); start > 0) {
    stats_.garbage_bytes += start;
    consume(start);
    return Step::kGarbage;
  }
  if (size_ < kPrefixSize) return Step::kNeedMore;
  const std::size_t length = get_u16(buffer_, 5);
  rejected_.id = buffer_[4];
  rejected_.instruction = size_ > kPrefixSize ? buffer_[kPrefixSize] : 0;
  if (length < 3 || kPrefixSize + length > kMaxPacketSize)
    return reject(RejectedPacket::Reason::kLength, stats_.length_errors);
  const std::size_t total = kPrefixSize + length;
  if (size_ < total) return Step::kNeedMore;
  rejected_.instruction = buffer_[kPrefixSize];
  const std::span<const std::uint8_t> raw(buffer_.data(), total);
  if (crc16(raw.first(total - 2)) != get_u16(raw, total - 2))
    return reject(RejectedPacket::Reason::kCrc, stats_.crc_errors);
  const std::uint8_t id = buffer_[4];
  const std::uint8_t instruction = buffer_[kPrefixSize];
  const bool fast_reply =
      id == kBroadcastId && instruction == static_cast<std::uint8_t>(Instruction::kStatus);
  std::size_t body_size = 0;
  if (!destuff_body(raw.subspan(kPrefixSize, length - 2), fast_reply, body_size))
    return reject(RejectedPacket::Reason::kStuffing, stats_.stuffing_errors);
  packet_.id = id;
  packet_.instruction = instruction;
  packet_.raw = raw;
  std::span<const std::uint8_t> params(body_.data() + 1, body_size - 1);
  if (packet_.is_status()) {
    if (params.empty()) return reject(RejectedPacket::Reason::kLength, stats_.length_errors);
    packet_.error = params[0];
    params = params.subspan(1);
  } else {
    packet_.error = 0;
  }
  packet_.params = params;
  packet_size_ = total;
  ++stats_.packets;
  return Step::kPacket;
}

}  // namespace armlab::dxl
