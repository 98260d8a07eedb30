// The emulator's instruction handling (hil/src/bus.cpp, bus_instructions.cpp): any bytes at
// any times in, status packets out. Every reply is made of well-formed status packets, sent
// no earlier than asked; afterwards every writable register holds a value its range allows,
// and every joint is finite and within its mechanical stops.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <vector>

#include "armlab/dxl/control_table.hpp"
#include "armlab/hil/bus.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace armlab;

void check_replies(const std::vector<hil::Transmission>& out, double now) {
  // A Fast reply goes out slot by slot; together the transmissions are whole packets.
  std::vector<std::uint8_t> bytes;
  for (const hil::Transmission& t : out) {
    ARMLAB_FUZZ_CHECK(t.start >= now - 1e-12, "reply at %.9f s, asked at %.9f s", t.start, now);
    bytes.insert(bytes.end(), t.bytes.begin(), t.bytes.end());
  }
  dxl::StreamParser parser;
  parser.feed(bytes, [&](const dxl::Packet& p) {
    ARMLAB_FUZZ_CHECK(p.is_status(), "instruction 0x%02x sent by a servo", unsigned{p.instruction});
  });
  const dxl::ParserStats& s = parser.stats();
  ARMLAB_FUZZ_CHECK(parser.pending() == 0 && s.garbage_bytes == 0 && s.crc_errors == 0 &&
                        s.length_errors == 0 && s.stuffing_errors == 0,
                    "%zu bytes in %zu transmissions: %llu packets, %zu pending, %llu garbage, "
                    "%llu CRC errors",
                    bytes.size(), out.size(), static_cast<unsigned long long>(s.packets),
                    parser.pending(), static_cast<unsigned long long>(s.garbage_bytes),
                    static_cast<unsigned long long>(s.crc_errors));
}

void check_servos(const hil::ServoBus& bus) {
  for (const hil::EmulatedServo& servo : bus.servos()) {
    ARMLAB_FUZZ_CHECK(servo.id() <= dxl::kMaxId, "ID %u", unsigned{servo.id()});
    for (const dxl::ControlItem& item : servo.model().items) {
      if (item.access != dxl::Access::kReadWrite) continue;
      const std::int64_t v = servo.value(item.address);
      ARMLAB_FUZZ_CHECK(v >= item.min && v <= item.max, "servo %u %.*s = %lld outside %lld..%lld",
                        unsigned{servo.id()}, static_cast<int>(item.name.size()), item.name.data(),
                        static_cast<long long>(v), static_cast<long long>(item.min),
                        static_cast<long long>(item.max));
    }
  }
  for (const hil::JointState& j : bus.joints()) {
    ARMLAB_FUZZ_CHECK(std::isfinite(j.position) && std::isfinite(j.velocity) &&
                          j.position >= j.config->lower - 1e-9 &&
                          j.position <= j.config->upper + 1e-9,
                      "%s at %g rad (%g rad/s), travel %g..%g", j.config->name.c_str(), j.position,
                      j.velocity, j.config->lower, j.config->upper);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  hil::BusOptions options;
  options.pace = in.ConsumeBool();
  if (in.ConsumeBool()) options.initial_state = hil::InitialState::kFactory;
  hil::ServoBus bus(fuzz::arm(), options);
  std::vector<hil::Transmission> out;
  double now = 0;
  while (in.remaining_bytes() > 0) {
    // [0.01 ms] between chunks: within and beyond the inter-byte timeout, 25 ms at most.
    now += static_cast<double>(in.ConsumeIntegralInRange(0, 2500)) * 1e-5;
    const auto bytes =
        in.ConsumeBytes<std::uint8_t>(in.ConsumeIntegralInRange<std::size_t>(1, 400));
    out.clear();
    bus.receive(bytes, now, out);
    check_replies(out, now);
  }
  check_servos(bus);
  return 0;
}
