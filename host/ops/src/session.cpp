#include "armlab/host/ops/session.hpp"

#include <spdlog/spdlog.h>

#include "armlab/common/endpoint.hpp"
#include "armlab/host/clients/host_clock.hpp"
#include "controller.pb.h"

namespace armlab::host::ops {

namespace pb = armlab::controller::v1;

std::unique_ptr<ControllerClient> connect(const Connection& c) {
  const Endpoint ep = parse_endpoint(c.controller, "--controller", false);
  spdlog::debug("connecting to armlab-controller {}:{} as '{}'{}", ep.host, ep.port, c.name,
                c.command ? " with the command lock" : " (observer)");
  return std::make_unique<ControllerClient>(ep.host, ep.port, c.name, c.command, c.timeout,
                                            c.token);
}

ArmSession::ArmSession(ArmConfig config, const Connection& c)
    : config_(std::move(config)), client_(connect(c)) {}

namespace {
// Each wait: long enough for several messages at the default stream rate (50 Hz). A loop
// that stops counting cycles, or a bus that stops reading (the stamp stays), ends the wait
// at kSettleAtMost with the latest message.
constexpr std::chrono::milliseconds kSettle{1000};
constexpr double kSettleAtMost = 0.5;  // [s] of host-clock time
}  // namespace

pb::ControllerStatus settled_status(ControllerClient& c) {
  const double until = clock::now() + kSettleAtMost;
  const std::uint64_t first = c.next_status(kSettle).loop().cycles();
  pb::ControllerStatus s;
  do {
    s = c.next_status(kSettle);
  } while (s.loop().cycles() < first + 2 && clock::now() < until);
  return s;
}

pb::JointState settled_state(ControllerClient& c) {
  const double until = clock::now() + kSettleAtMost;
  pb::JointState s = c.next_state(kSettle);
  for (int newer = 0; newer < 2 && clock::now() < until;) {
    const std::int64_t stamp = s.stamp_ns();
    s = c.next_state(kSettle);
    if (s.stamp_ns() > stamp) ++newer;
  }
  return s;
}

}  // namespace armlab::host::ops
