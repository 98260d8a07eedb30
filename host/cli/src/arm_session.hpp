// What the arm's subcommands share: the arm description, a session with armlab-controller
// (ops/session.hpp) made from the global options, and the output of a move.
#pragma once

#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/kinematics.hpp"
#include "armlab/host/clients/controller_client.hpp"
#include "armlab/host/ops/move.hpp"
#include "armlab/host/ops/session.hpp"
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

  ops::ArmSession session;
  const ArmConfig& config;
  ControllerClient& client;
};

using ops::settled_state;
using ops::settled_status;

// Prints a move's result ("WHAT: SUCCEEDED in ..." or JSON); returns 0 when it succeeded,
// else 3.
int print_move(const ops::MoveResult& r, bool as_json);

}  // namespace armlab::host::cli
