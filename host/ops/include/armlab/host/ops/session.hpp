// The arm session every operation runs in: the arm description and a client of
// armlab-controller, holding its command lock (or an observer's), and the waits for the
// controller's status and state once a command has taken effect. Every wait is on the host
// clock (clients/host_clock.hpp), so a session runs the same in lockstep.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "armlab/common/arm_config.hpp"
#include "armlab/host/clients/controller_client.hpp"

namespace armlab::controller::v1 {
class ControllerStatus;
class JointState;
}  // namespace armlab::controller::v1

namespace armlab::host::ops {

// Where the controller is and who asks.
struct Connection {
  std::string controller = "127.0.0.1:47600";  // HOST:PORT
  std::string token;                           // the controller's token, or empty
  std::string name = "armlab-host";            // the client's name in the controller's log
  bool command = true;                         // the command lock; false: an observer
  std::chrono::milliseconds timeout{3000};
};

// A client of `c.controller`; throws Error naming a bad address, CommandRejected when the
// lock is taken or the token refused.
[[nodiscard]] std::unique_ptr<ControllerClient> connect(const Connection& c);

// The arm description and its client, connected once the description has loaded.
class ArmSession {
 public:
  ArmSession(ArmConfig config, const Connection& c);
  [[nodiscard]] const ArmConfig& config() const noexcept { return config_; }
  [[nodiscard]] ControllerClient& client() noexcept { return *client_; }

 private:
  ArmConfig config_;
  std::unique_ptr<ControllerClient> client_;
};

// The controller's status and state once a command just acknowledged has taken effect: the
// first message streamed after an Ack may carry a snapshot from before the cycle that ran
// the command, so these wait for two more loop cycles (status) or bus reads (state), at most
// half a second of host-clock time.
[[nodiscard]] armlab::controller::v1::ControllerStatus settled_status(ControllerClient& c);
[[nodiscard]] armlab::controller::v1::JointState settled_state(ControllerClient& c);

}  // namespace armlab::host::ops
