// The loop's published state as the messages the command server streams (JointState and
// ControllerStatus), encoded into messages kept and reused from one state to the next, so
// that streaming allocates nothing per message once their fields have grown to size.
// Single thread (the server's); a returned message is valid until the next call.
#pragma once

#include <memory>
#include <string>

#include "armlab/common/arm_config.hpp"
#include "armlab/controller/control_loop.hpp"

namespace armlab::controller::v1 {
class ServerMessage;
}  // namespace armlab::controller::v1

namespace armlab::controller {

class StateStream {
 public:
  explicit StateStream(const ArmConfig& config);
  ~StateStream();
  StateStream(const StateStream&) = delete;
  StateStream& operator=(const StateStream&) = delete;

  // A ServerMessage holding the state's JointState.
  [[nodiscard]] const v1::ServerMessage& joint_state(const LoopState& st);
  // A ServerMessage holding the loop's ControllerStatus (`command_client`: the name of the
  // client holding the command lock, "" for none; `estop_from`: the latched emergency
  // stop's reason, as fill_controller_status takes it).
  [[nodiscard]] const v1::ServerMessage& controller_status(const LoopState& st,
                                                           const std::string& command_client,
                                                           const std::string& estop_from = {});

 private:
  const ArmConfig& config_;
  std::unique_ptr<v1::ServerMessage> joint_state_;
  std::unique_ptr<v1::ServerMessage> status_;
};

}  // namespace armlab::controller
