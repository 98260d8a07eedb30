// What the arm's subcommands share: the arm description, a connection to armlab-controller
// and a time-optimal joint move with its report.
#pragma once

#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/kinematics.hpp"
#include "armlab/host/clients/controller_client.hpp"
#include "controller.pb.h"
#include "registry.hpp"

namespace armlab::host::cli {

[[nodiscard]] inline double deg(double rad) {
  return rad * 180.0 / kPi;
}

// The arm description named by --config.
[[nodiscard]] ArmConfig load_config(const GlobalOptions& g);

// The arm description and a client of the --controller: with the command lock unless
// `command` is false (an observer). Loads the description first, then connects.
struct ArmSession {
  explicit ArmSession(const GlobalOptions& g, const std::string& client_name = "armlab-host",
                      bool command = true);

  const ArmConfig config;
  ControllerClient client;
};

// The controller's status and state once a command just acknowledged has taken effect: the
// first message streamed after an Ack may carry a snapshot from before the cycle that ran
// the command, so these wait for two more loop cycles (status) or bus reads (state).
[[nodiscard]] armlab::controller::v1::ControllerStatus settled_status(ControllerClient& c);
[[nodiscard]] armlab::controller::v1::JointState settled_state(ControllerClient& c);

// Moves the arm to `goal` [rad] in the shortest time the limits allow and prints the result
// ("WHAT: SUCCEEDED in ..." or JSON); returns 0 when it succeeded, else 3.
int move_to(ArmSession& s, const std::vector<double>& goal, bool as_json, const std::string& what);

}  // namespace armlab::host::cli
