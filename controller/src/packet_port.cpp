#include "armlab/controller/packet_port.hpp"

#include <algorithm>
#include <array>

namespace armlab::controller {

dxl::Packet StatusPacket::view() const noexcept {
  dxl::Packet p;
  p.id = id;
  p.instruction = static_cast<std::uint8_t>(dxl::Instruction::kStatus);
  p.error = error;
  p.params = params();
  p.raw = raw.view();
  return p;
}

bool PacketPort::send(std::span<const std::uint8_t> instruction,
                      Clock::time_point deadline) noexcept {
  port_.flush_input();
  parser_.reset();
  rx_size_ = rx_at_ = 0;
  received_ = 0;
  header_matched_ = 0;
  return port_.write(instruction, deadline);
}

RxResult PacketPort::receive(StatusPacket& out, Clock::time_point deadline,
                             std::size_t byte_budget) noexcept {
  for (;;) {
    // Feed buffered bytes one at a time until a status packet completes, so that bytes
    // after it stay buffered for the next call.
    bool got = false;
    while (rx_at_ < rx_size_ && !got) {
      parser_.feed(std::span<const std::uint8_t>(rx_.data() + rx_at_, 1),
                   [&](const dxl::Packet& p) {
                     if (!p.is_status()) return;
                     out.id = p.id;
                     out.error = p.error;
                     out.param_size = p.params.size();
                     std::copy(p.params.begin(), p.params.end(), out.param_storage.begin());
                     std::copy(p.raw.begin(), p.raw.end(), out.raw.storage().begin());
                     out.raw.resize(p.raw.size());
                     got = true;
                   });
      ++rx_at_;
    }
    if (got) return RxResult::kOk;
    // Every byte of the expected reply has come and no valid packet is left in them.
    if (byte_budget > 0 && received_ >= byte_budget && rx_at_ >= rx_size_)
      return RxResult::kTimeout;
    const auto now = Clock::now();
    if (now >= deadline) return RxResult::kTimeout;
    const auto wait = std::chrono::duration_cast<std::chrono::microseconds>(deadline - now);
    const long n = port_.read(rx_, wait);
    if (n < 0) return RxResult::kIoError;
    rx_size_ = static_cast<std::size_t>(n);
    rx_at_ = 0;
    count(std::span<const std::uint8_t>(rx_.data(), rx_size_));
  }
}

void PacketPort::count(std::span<const std::uint8_t> bytes) noexcept {
  constexpr std::array<std::uint8_t, 3> kStart{dxl::kHeader0, dxl::kHeader1, dxl::kHeader2};
  std::size_t i = 0;
  for (; i < bytes.size() && header_matched_ < kStart.size(); ++i) {
    const std::uint8_t b = bytes[i];
    if (b == kStart[header_matched_]) {
      ++header_matched_;
    } else if (b != dxl::kHeader0) {
      header_matched_ = 0;  // (a third FF keeps FF FF in hand)
    }
    if (header_matched_ == kStart.size()) received_ = kStart.size();
  }
  if (header_matched_ == kStart.size()) received_ += bytes.size() - i;
}

RxResult PacketPort::transact(std::span<const std::uint8_t> instruction, std::uint8_t expect_id,
                              StatusPacket& out, std::chrono::microseconds timeout,
                              std::size_t byte_budget) noexcept {
  return transact_until(instruction, expect_id, out, Clock::now() + timeout, byte_budget);
}

RxResult PacketPort::transact_until(std::span<const std::uint8_t> instruction,
                                    std::uint8_t expect_id, StatusPacket& out,
                                    Clock::time_point deadline, std::size_t byte_budget) noexcept {
  if (!send(instruction, deadline)) return RxResult::kIoError;
  for (;;) {
    const RxResult r = receive(out, deadline, byte_budget);
    if (r != RxResult::kOk || out.id == expect_id) return r;
  }
}

}  // namespace armlab::controller
