// Stopping the arm and recovering: estop, reset-estop, clear-fault and reboot JOINT|ID. Each
// prints the controller's answer and then what the controller reports once the command has
// taken effect: the lifecycle and the emergency stop's latch, and for a reboot the servo's
// health line. Exit 0 when the controller accepted, 2 when it refused (the answer says why).
// estop and reset-estop connect as observers: the stop goes through whoever holds the command
// lock (the controller keeps places for it however many clients are connected).
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "arm_session.hpp"
#include "armlab/common/auth.hpp"
#include "armlab/common/endpoint.hpp"
#include "armlab/host/clients/servo_health.hpp"
#include "armlab/host/clients/servo_select.hpp"
#include "controller.pb.h"
#include "health_output.hpp"
#include "registry.hpp"

namespace armlab::host::cli {

namespace {

namespace pb = armlab::controller::v1;
using json = nlohmann::json;

// Runs `command` on the client; the controller's refusal, if it refused.
template <typename F>
std::optional<std::string> refusal_of(F&& command) {
  try {
    command();
    return std::nullopt;
  } catch (const CommandRejected& e) {
    return std::string(e.what());
  }
}

json latch_json(const pb::ControllerStatus& st) {
  return {{"estop_latched", st.estop_latched()},
          {"estop_reason", st.estop_reason()},
          {"lifecycle", pb::ControllerStatus::Lifecycle_Name(st.lifecycle())},
          {"moving", st.moving()}};
}

// The outcome of estop or reset-estop (`what`), with the controller's status after it.
int print_latch(const GlobalOptions& g, const std::string& what,
                const std::optional<std::string>& refused, const pb::ControllerStatus& st) {
  if (g.json) {
    json j = latch_json(st);
    j[what] = refused ? "refused" : "accepted";
    j["message"] = refused.value_or("");
    std::cout << j.dump() << "\n";
  } else {
    std::cout << what << ": " << (refused ? "refused: " + *refused : "accepted") << "\ncontroller "
              << lifecycle_text(st) << (st.moving() ? ", moving" : ", not moving") << "\n";
  }
  return refused ? 2 : 0;
}

// estop: from a fresh observer's connection, tried again while the controller closes it
// before its Hello (a flood of other connections), for up to 2 s.
int run_estop(const GlobalOptions& g) {
  (void)load_config(g);  // a broken --config is named before anything else
  const Endpoint ep = parse_endpoint(g.controller, "--controller", false);
  const std::string token =
      g.token_file.empty() ? std::string() : auth::read_token_file(g.token_file, "--token-file");
  std::unique_ptr<ControllerClient> client;
  const auto refused =
      refusal_of([&] { client = connect_and_stop(ep.host, ep.port, "armlab-host estop", token); });
  if (!client) throw CommandRejected(0, refused.value_or("emergency stop refused"));
  return print_latch(g, "estop", refused, settled_status(*client));
}

int run_reset_estop(const GlobalOptions& g) {
  ArmSession s(g, "armlab-host reset-estop", false);
  const auto refused = refusal_of([&] { s.client.reset_emergency_stop(); });
  return print_latch(g, "reset-estop", refused, settled_status(s.client));
}

int run_clear_fault(const GlobalOptions& g) {
  ArmSession s(g, "armlab-host clear-fault");
  const auto refused = refusal_of([&] { s.client.clear_fault(); });
  const pb::ControllerStatus st = settled_status(s.client);
  if (g.json) {
    std::cout << json{{"clear_fault", refused ? "refused" : "accepted"},
                      {"message", refused.value_or("")},
                      {"lifecycle", pb::ControllerStatus::Lifecycle_Name(st.lifecycle())},
                      {"fault_reason", st.fault_reason()}}
                     .dump()
              << "\n";
  } else {
    std::cout << "clear-fault: " << (refused ? "refused: " + *refused : "accepted")
              << "\ncontroller " << lifecycle_text(st) << "\n";
  }
  return refused ? 2 : 0;
}

int run_reboot(const GlobalOptions& g, const std::string& which) {
  // Named before connecting: a wrong name is refused even with no controller to ask.
  const std::uint8_t id = select_servo(load_config(g), which, "reboot");
  ArmSession s(g, "armlab-host reboot");
  const std::string label = servo_label(s.config, id);
  std::cout << (g.json ? "" : "reboot: " + label + " ...\n") << std::flush;
  const auto refused = refusal_of([&] { s.client.reboot_servo(id); });
  const pb::JointState js = settled_state(s.client);
  const pb::ControllerStatus st = s.client.status();
  const ServoHealthReport health = health_of(s.config, js, id);
  if (g.json) {
    std::cout << json{{"reboot", id},
                      {"servo", label},
                      {"accepted", !refused},
                      {"message", refused.value_or("")},
                      {"lifecycle", pb::ControllerStatus::Lifecycle_Name(st.lifecycle())},
                      {"fault_reason", st.fault_reason()},
                      {"health", servo_json(health)}}
                     .dump()
              << "\n";
  } else {
    std::cout << "reboot: " << label << (refused ? ": refused: " + *refused : ": done") << "\n"
              << "  " << describe(health) << "\ncontroller " << lifecycle_text(st) << "\n";
  }
  return refused ? 2 : 0;
}

}  // namespace

void register_recovery_commands(Registry& r) {
  const GlobalOptions& g = r.globals();
  r.add("estop",
        "Emergency stop: the arm stops at once (or torque goes off, per the config) and the stop "
        "latches until reset-estop; works whoever holds the command lock",
        [&g] { return run_estop(g); });
  r.add("reset-estop",
        "Clear the emergency stop's latch so that the arm may move again (it goes on holding); "
        "needs the command lock to be free (or held by this client)",
        [&g] { return run_reset_estop(g); });
  r.add("clear-fault",
        "Leave FAULT once the servos answer again (ClearFault); prints the lifecycle after",
        [&g] { return run_clear_fault(g); });
  auto which = std::make_shared<std::string>();
  auto* reboot = r.add(
      "reboot",
      "Reboot a servo to clear its hardware error (overload, overheating, ...): the controller "
      "turns its torque off, reboots it, restores its settings and its torque as before",
      [which, &g] { return run_reboot(g, *which); });
  reboot
      ->add_option("JOINT|ID", *which,
                   "A joint (elbow, gripper: the servo that drives it), a servo's name "
                   "(shoulder_shadow) or a servo ID")
      ->required();
}

}  // namespace armlab::host::cli
