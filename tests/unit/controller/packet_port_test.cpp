// PacketPort's byte budget: a corrupted reply is given up early, but the tail of a late
// reply that came in after send() discarded the input does not count against the next one.
#include "armlab/controller/packet_port.hpp"

#include <gtest/gtest.h>

#include <array>
#include <deque>
#include <vector>

#include "armlab/dxl/packet.hpp"

namespace armlab::controller {
namespace {

// A port whose reads return the given chunks one by one, then nothing.
class ChunkPort final : public BusPort {
 public:
  std::deque<std::vector<std::uint8_t>> chunks;
  bool write(std::span<const std::uint8_t>, Clock::time_point) noexcept override { return true; }
  long read(std::span<std::uint8_t> out, std::chrono::microseconds) noexcept override {
    if (chunks.empty()) return 0;
    const std::vector<std::uint8_t> c = chunks.front();
    chunks.pop_front();
    std::copy(c.begin(), c.end(), out.begin());
    return static_cast<long>(c.size());
  }
  void flush_input() noexcept override {}
};

std::vector<std::uint8_t> status(std::uint8_t id, std::uint32_t position) {
  std::array<std::uint8_t, 4> params{};
  dxl::put_u32(params, 0, position);
  std::array<std::uint8_t, 64> out{};
  const std::size_t n = dxl::encode_status(id, 0, params, out);
  return {out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n)};
}

constexpr std::array<std::uint8_t, 1> kPing{0x01};

RxResult receive(ChunkPort& port, StatusPacket& got, std::size_t budget) {
  PacketPort p(port);
  if (!p.send(kPing)) return RxResult::kIoError;
  return p.receive(got, PacketPort::Clock::now() + std::chrono::milliseconds(20), budget);
}

TEST(PacketPortBudget, ALateReplysTailDoesNotCountAgainstTheReplyBehindIt) {
  const std::vector<std::uint8_t> reply = status(4, 2048);
  const std::vector<std::uint8_t> old = status(4, 1000);
  ChunkPort port;
  // The last 9 bytes of the previous cycle's reply, then this one in two reads: the tail
  // and the first part together make up the budget before the reply is whole.
  port.chunks.emplace_back(old.end() - 9, old.end());
  port.chunks.emplace_back(reply.begin(), reply.begin() + 8);
  port.chunks.emplace_back(reply.begin() + 8, reply.end());
  StatusPacket got;
  const RxResult r = receive(port, got, reply.size());
  ASSERT_EQ(r, RxResult::kOk) << "tail 9 bytes, reply " << reply.size() << " bytes, budget "
                              << reply.size();
  EXPECT_EQ(got.id, 4);
  EXPECT_EQ(dxl::get_u32(got.params(), 0), 2048U);
}

TEST(PacketPortBudget, ACorruptedReplyIsGivenUpOnceItsBytesHaveCome) {
  std::vector<std::uint8_t> reply = status(4, 2048);
  reply.back() ^= 0x5A;  // bad CRC
  ChunkPort port;
  port.chunks.emplace_back(reply.begin(), reply.end());
  StatusPacket got;
  const auto start = PacketPort::Clock::now();
  EXPECT_EQ(receive(port, got, reply.size()), RxResult::kTimeout);
  const double waited = std::chrono::duration<double>(PacketPort::Clock::now() - start).count();
  EXPECT_LT(waited, 0.015) << "given up after " << waited * 1e3 << " ms, the deadline is 20 ms";
}

TEST(PacketPortBudget, AHeaderSplitAcrossReadsAndRepeatedFfsStillStartTheCount) {
  // FF FF FF FD ...: the count starts at the header's first FF of the pair before FD.
  std::vector<std::uint8_t> reply = status(2, 77);
  reply.insert(reply.begin(), 0xFF);
  reply.back() ^= 0x5A;
  ChunkPort port;
  port.chunks.emplace_back(reply.begin(), reply.begin() + 2);
  port.chunks.emplace_back(reply.begin() + 2, reply.end());
  StatusPacket got;
  const auto start = PacketPort::Clock::now();
  EXPECT_EQ(receive(port, got, reply.size() - 1), RxResult::kTimeout);
  const double waited = std::chrono::duration<double>(PacketPort::Clock::now() - start).count();
  EXPECT_LT(waited, 0.015) << "given up after " << waited * 1e3 << " ms, the deadline is 20 ms";
}

}  // namespace
}  // namespace armlab::controller
