#include "arm_session.hpp"

#include <spdlog/spdlog.h>

#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "armlab/common/auth.hpp"
#include "armlab/common/endpoint.hpp"
#include "armlab/host/motion/planner.hpp"
#include "controller.pb.h"

namespace armlab::host::cli {

namespace {

namespace pb = armlab::controller::v1;
using json = nlohmann::json;

ControllerClient connect(const GlobalOptions& g, const std::string& name, bool command) {
  const Endpoint ep = parse_endpoint(g.controller, "--controller", false);
  spdlog::debug("connecting to armlab-controller {}:{} as '{}'{}", ep.host, ep.port, name,
                command ? " with the command lock" : " (observer)");
  const std::string token =
      g.token_file.empty() ? std::string() : auth::read_token_file(g.token_file, "--token-file");
  return ControllerClient(ep.host, ep.port, name, command, std::chrono::milliseconds(3000), token);
}

}  // namespace

ArmConfig load_config(const GlobalOptions& g) {
  spdlog::debug("arm description {}", g.config_path);
  return load_arm_config(g.config_path);
}

ArmSession::ArmSession(const GlobalOptions& g, const std::string& client_name, bool command)
    : config(load_config(g)), client(connect(g, client_name, command)) {}

namespace {
// Each wait: long enough for several messages at the default stream rate (50 Hz). A loop
// that stops counting cycles, or a bus that stops reading (the stamp stays), ends the wait
// at kSettleAtMost with the latest message.
constexpr std::chrono::milliseconds kSettle{1000};
constexpr std::chrono::milliseconds kSettleAtMost{500};
}  // namespace

pb::ControllerStatus settled_status(ControllerClient& c) {
  const auto until = std::chrono::steady_clock::now() + kSettleAtMost;
  const std::uint64_t first = c.next_status(kSettle).loop().cycles();
  pb::ControllerStatus s;
  do {
    s = c.next_status(kSettle);
  } while (s.loop().cycles() < first + 2 && std::chrono::steady_clock::now() < until);
  return s;
}

pb::JointState settled_state(ControllerClient& c) {
  const auto until = std::chrono::steady_clock::now() + kSettleAtMost;
  pb::JointState s = c.next_state(kSettle);
  for (int newer = 0; newer < 2 && std::chrono::steady_clock::now() < until;) {
    const std::int64_t stamp = s.stamp_ns();
    s = c.next_state(kSettle);
    if (s.stamp_ns() > stamp) ++newer;
  }
  return s;
}

int move_to(ArmSession& s, const std::vector<double>& goal, bool as_json, const std::string& what) {
  ControllerClient& c = s.client;
  torque_on_if_off(c);
  // Plan from the setpoint the controller holds, so the first segment has no offset to make up.
  const std::vector<double> from = present_joints(c, s.config.arm_joint_count(), true);
  const JointPlanner planner(s.config);
  TimedMove m = planner.plan({from, goal});
  // Arrive properly: about 1 mm at full reach, well above one encoder count (1.5 mrad).
  m.trajectory.goal_tolerance = 0.003;
  if (m.trajectory.points.empty()) {
    if (as_json)
      std::cout << json{{"move", what}, {"state", "SUCCEEDED"}, {"duration_s", 0.0}}.dump() << "\n";
    else
      std::cout << what << ": already there\n";
    return 0;
  }
  spdlog::debug("{}: {} trajectory points over {:.3f} s", what, m.trajectory.points.size(),
                m.duration);
  const auto r = c.execute(m.trajectory,
                           std::chrono::milliseconds(static_cast<long>(m.duration * 1000) + 5000));
  const std::vector<double> reached = present_joints(c, s.config.arm_joint_count());
  if (as_json) {
    std::cout << json{{"move", what},
                      {"state", r.state},
                      {"reason", r.reason},
                      {"duration_s", m.duration},
                      {"lower_bound_s", m.lower_bound},
                      {"max_tracking_error_rad", r.max_tracking_error},
                      {"joints_rad", reached}}
                     .dump()
              << "\n";
  } else {
    std::cout << what << ": " << r.state << (r.reason.empty() ? "" : " (" + r.reason + ")")
              << " in " << std::setprecision(3) << m.duration << " s (the limits allow "
              << m.lower_bound << " s for the slowest joint alone)\n";
  }
  return r.succeeded ? 0 : 3;
}

}  // namespace armlab::host::cli
