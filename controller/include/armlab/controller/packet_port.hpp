// Instruction/status exchange with the servos over a SerialPort: sends instruction packets
// and collects status packets until a deadline. Allocation free and exception free, for
// use inside the control cycle.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <span>

#include "armlab/controller/serial_port.hpp"
#include "armlab/dxl/packet.hpp"
#include "armlab/dxl/parser.hpp"

namespace armlab::controller {

enum class RxResult : std::uint8_t {
  kOk,
  kTimeout,  // nothing valid arrived before the deadline
  kIoError,  // the port failed
};

// A status packet copied out of the parser.
struct StatusPacket {
  std::uint8_t id = 0;
  std::uint8_t error = 0;
  std::size_t param_size = 0;
  std::array<std::uint8_t, dxl::kMaxPacketSize> param_storage{};
  dxl::PacketBuffer raw;  // as received, for Fast replies' slot CRCs

  [[nodiscard]] std::span<const std::uint8_t> params() const noexcept {
    return {param_storage.data(), param_size};
  }
  // A view the Fast-slot walker understands.
  [[nodiscard]] dxl::Packet view() const noexcept;
};

class PacketPort {
 public:
  using Clock = std::chrono::steady_clock;

  explicit PacketPort(BusPort& port) : port_(port) {}

  // Discards stale input, then writes the instruction (giving up at `deadline`).
  [[nodiscard]] bool send(std::span<const std::uint8_t> instruction,
                          Clock::time_point deadline = Clock::time_point::max()) noexcept;
  // The next status packet, waiting until `deadline`. With `byte_budget`, gives up early
  // once that many bytes came, counted from the first packet header after send(), without
  // a valid packet (a corrupted reply). Bytes before that header (the tail of a reply that
  // was still on its way when send() discarded the input) do not count: the reply itself
  // may still be coming behind them.
  [[nodiscard]] RxResult receive(StatusPacket& out, Clock::time_point deadline,
                                 std::size_t byte_budget = 0) noexcept;
  // send() + receive() of one status from `expect_id`; other IDs' packets are skipped.
  [[nodiscard]] RxResult transact(std::span<const std::uint8_t> instruction, std::uint8_t expect_id,
                                  StatusPacket& out, std::chrono::microseconds timeout,
                                  std::size_t byte_budget = 0) noexcept;
  // The same, over by `deadline` whatever happens.
  [[nodiscard]] RxResult transact_until(std::span<const std::uint8_t> instruction,
                                        std::uint8_t expect_id, StatusPacket& out,
                                        Clock::time_point deadline,
                                        std::size_t byte_budget = 0) noexcept;

  [[nodiscard]] const dxl::ParserStats& stats() const noexcept { return parser_.stats(); }
  [[nodiscard]] BusPort& port() noexcept { return port_; }

 private:
  BusPort& port_;
  dxl::StreamParser parser_;
  std::array<std::uint8_t, 512> rx_{};
  std::size_t rx_size_ = 0;  // bytes read but not yet fed
  std::size_t rx_at_ = 0;
  std::size_t received_ = 0;        // bytes read since the first header after send()
  std::size_t header_matched_ = 0;  // of that header's first three bytes (FF FF FD); 3: found
  void count(std::span<const std::uint8_t> bytes) noexcept;
};

}  // namespace armlab::controller
