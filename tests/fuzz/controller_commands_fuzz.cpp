// The controller's message handling: a byte stream framed and capped as the command server
// reads it, each frame parsed as a ClientMessage and decoded (controller/src/command_codec.cpp)
// as the server does, and every command that decodes given to a ControlCore driving the
// emulated servos for some cycles. A trajectory that decodes passes validation, and the
// commanded positions stay finite and within the joints' limits.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <memory>

#include "armlab/common/framing.hpp"
#include "armlab/controller/bus_master.hpp"
#include "armlab/controller/command_codec.hpp"
#include "armlab/controller/command_server.hpp"
#include "armlab/controller/control_core.hpp"
#include "armlab/hil/bus.hpp"
#include "controller.pb.h"
#include "fuzz_support.hpp"
#include "support/emulated_port.hpp"

namespace {

using namespace armlab;
using namespace armlab::controller;
namespace pb = armlab::controller::v1;

// The controller on the emulated bus, on a simulated clock.
struct Rig {
  hil::ServoBus hil{fuzz::arm(), hil::BusOptions{}};
  test::EmulatedPort port{hil};
  BusMaster bus{port, fuzz::arm()};
  ControlCore core{fuzz::arm(), bus};
  TrajectoryExecutor executors[2];
  double t = 0;
  const ControlCore::Clock::time_point base = ControlCore::Clock::now();

  ControlCore::Clock::time_point at() const {
    return base + std::chrono::duration_cast<ControlCore::Clock::duration>(
                      std::chrono::duration<double>(t));
  }
  void run(int cycles) {
    for (int i = 0; i < cycles; ++i) {
      t += core.period();
      port.set_time(t);
      hil.advance(t);
      core.client_seen(at(), true);
      core.cycle(at());
      check();
    }
  }
  void check() const {
    const StateSnapshot& s = core.state();
    const JointLimits& l = core.limits();
    for (std::size_t j = 0; j < l.joints; ++j) {
      ARMLAB_FUZZ_CHECK(std::isfinite(s.commanded[j]) && s.commanded[j] >= l.lower[j] - 1e-9 &&
                            s.commanded[j] <= l.upper[j] + 1e-9,
                        "joint %zu commanded %g rad, limits %g..%g", j, s.commanded[j], l.lower[j],
                        l.upper[j]);
    }
  }
  TrajectoryExecutor& spare() {
    return core.executor() == &executors[0] ? executors[1] : executors[0];
  }
  // Gives the command to the core and runs cycles until its result, or `cycles` at most.
  void command(const Command& c, TrajectoryExecutor* prepared, int cycles) {
    CommandResult r;
    if (!core.command(c, prepared, at(), r)) {
      for (int i = 0; i < 400 && !core.pop_result(r); ++i) run(1);
    }
    run(cycles);
    TrajectoryEvent e;
    while (core.pop_event(e)) (void)event_reason(fuzz::arm(), e);
    (void)result_message(fuzz::arm(), r);
  }
};

void handle(Rig& rig, const pb::ClientMessage& m, int cycles) {
  const ArmConfig& config = fuzz::arm();
  if (m.command_case() == pb::ClientMessage::kHello) {
    (void)version_error(m.hello().protocol_version());
    return;
  }
  if (m.command_case() == pb::ClientMessage::kSetStreamRate) {
    (void)stream_rate_error(m.set_stream_rate().rate());
    return;
  }
  if (m.command_case() == pb::ClientMessage::kTrajectory) {
    static Trajectory t;
    JointVector held{};
    for (std::size_t j = 0; j < held.size(); ++j) held[j] = rig.core.state().commanded[j];
    const std::string error =
        decode_trajectory(config, rig.core.limits(), rig.core.period(), m.trajectory(), held, t);
    if (!error.empty()) return;
    const Rejection r = validate_waypoints(t, rig.core.limits(), rig.core.period());
    ARMLAB_FUZZ_CHECK(r.ok() && t.size >= 1 && t.size <= kMaxWaypoints,
                      "decoded trajectory of %zu waypoints fails validation: %s", t.size,
                      describe(r, config).c_str());
    TrajectoryExecutor& ex = rig.spare();
    ex.load(t);
    Command c;
    c.kind = Command::Kind::kTrajectory;
    rig.command(c, &ex, cycles);
    return;
  }
  const DecodedCommand d = decode_command(config, m);
  if (d.ok()) rig.command(d.command, nullptr, cycles);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  armlab::fuzz::quiet_protobuf();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const int cycles = in.ConsumeIntegralInRange(0, 40);  // after each command
  const bool torque = in.ConsumeBool();
  const std::string stream = in.ConsumeRemainingBytesAsString();
  auto rig = std::make_unique<Rig>();
  rig->core.configure();
  if (torque) {
    Command on;
    on.kind = Command::Kind::kTorqueOn;
    rig->command(on, nullptr, 2);
  }
  FrameDecoder decoder(ServerLimits{}.max_message);
  decoder.feed(std::string_view(stream));
  for (int frames = 0; frames < 16; ++frames) {
    std::string_view payload;
    const FrameDecoder::Status s = decoder.next(payload);
    if (s == FrameDecoder::Status::kTooLarge) {
      (void)oversized_error(decoder.oversized_length(), decoder.max_frame());
      decoder.skip();
      continue;
    }
    if (s != FrameDecoder::Status::kFrame && s != FrameDecoder::Status::kSkipped) break;
    if (s == FrameDecoder::Status::kSkipped) {
      (void)leading_sequence(payload);
      continue;
    }
    pb::ClientMessage m;
    if (m.ParseFromArray(payload.data(), static_cast<int>(payload.size()))) handle(*rig, m, cycles);
  }
  return 0;
}
