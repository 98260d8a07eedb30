// The controller's status decoders (controller/src/bus_master.cpp) on any reply: the state
// read (Fast Sync Read and its Sync Read fallback), Hardware Error Status, health, register
// writes and reboot, each answered with bytes from the input. A reading is fresh only when
// its servo answered, and a read that reports success has every servo fresh.
#include <fuzzer/FuzzedDataProvider.h>

#include <array>
#include <vector>

#include "armlab/controller/bus_master.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace armlab;
using namespace armlab::controller;

// Answers every instruction with the next reply from the input, in pieces; nothing left is an
// I/O error, so that no exchange waits for its deadline.
class ReplyPort final : public BusPort {
 public:
  explicit ReplyPort(FuzzedDataProvider& in) : in_(in) {}
  bool write(std::span<const std::uint8_t>, Clock::time_point) noexcept override {
    reply_ = in_.ConsumeBytes<std::uint8_t>(in_.ConsumeIntegralInRange<std::size_t>(0, 200));
    at_ = 0;
    return true;
  }
  long read(std::span<std::uint8_t> out, std::chrono::microseconds) noexcept override {
    if (at_ >= reply_.size()) return -1;
    const std::size_t n = std::min({out.size(), reply_.size() - at_, piece_});
    std::copy_n(reply_.begin() + static_cast<std::ptrdiff_t>(at_), n, out.begin());
    at_ += n;
    return static_cast<long>(n);
  }
  void flush_input() noexcept override {}
  void set_piece(std::size_t n) noexcept { piece_ = n; }

 private:
  FuzzedDataProvider& in_;
  std::vector<std::uint8_t> reply_;
  std::size_t at_ = 0;
  std::size_t piece_ = 64;
};

void check_state(const BusMaster& bus, std::span<const ServoReading> out, bool ok) {
  for (std::size_t i = 0; i < bus.servo_count(); ++i) {
    ARMLAB_FUZZ_CHECK(bus.read_each_cycle(i) || !out[i].fresh, "servo %zu not read, fresh", i);
    ARMLAB_FUZZ_CHECK(!ok || !bus.read_each_cycle(i) || out[i].fresh,
                      "read reported whole, servo %zu stale", i);
  }
  const BusStatistics& s = bus.statistics();
  ARMLAB_FUZZ_CHECK(s.read_failures <= s.reads, "%llu failures of %llu reads",
                    static_cast<unsigned long long>(s.read_failures),
                    static_cast<unsigned long long>(s.reads));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  ReplyPort port(in);
  BusMaster bus(port, fuzz::arm());
  std::array<ServoReading, kMaxServos> readings{};
  const auto deadline = [] { return BusMaster::Clock::now() + std::chrono::seconds(1); };
  while (in.remaining_bytes() > 0) {
    port.set_piece(in.ConsumeIntegralInRange<std::size_t>(1, 64));
    const std::size_t servo = in.ConsumeIntegralInRange<std::size_t>(0, bus.servo_count() - 1);
    switch (in.ConsumeIntegralInRange(0, 4)) {
      case 0: {
        const bool ok = bus.read_state(readings, deadline());
        check_state(bus, std::span<const ServoReading>(readings.data(), bus.servo_count()), ok);
        break;
      }
      case 1: {
        std::uint8_t bits = 0;
        (void)bus.read_hardware_error(servo, bits, deadline());
        break;
      }
      case 2: {
        std::uint16_t voltage = 0;
        std::uint8_t temperature = 0, error = 0;
        (void)bus.read_health(servo, voltage, temperature, error, deadline());
        break;
      }
      case 3:
        (void)bus.write_register(servo, 65, 1, 1, deadline());  // LED
        break;
      default:
        (void)bus.reboot(servo, deadline());
        break;
    }
  }
  return 0;
}
