#include "armlab/controller/state_stream.hpp"

#include "armlab/controller/command_codec.hpp"
#include "controller.pb.h"

namespace armlab::controller {

namespace pb = armlab::controller::v1;

StateStream::StateStream(const ArmConfig& config)
    : config_(config),
      joint_state_(std::make_unique<pb::ServerMessage>()),
      status_(std::make_unique<pb::ServerMessage>()) {
  (void)status_->mutable_controller_status()->mutable_loop();
}

StateStream::~StateStream() = default;

namespace {

// Clear() keeps repeated fields' elements and strings' capacity but deletes singular
// submessages; the loop statistics are taken out around it and kept.
void clear_keeping_loop(pb::ControllerStatus& cs) {
  pb::LoopStatistics* loop = cs.release_loop();
  cs.Clear();
  loop->Clear();
  cs.set_allocated_loop(loop);
}

}  // namespace

const pb::ServerMessage& StateStream::joint_state(const LoopState& st) {
  pb::JointState& js = *joint_state_->mutable_joint_state();
  js.Clear();
  fill_joint_state(config_, st.state, js);
  return *joint_state_;
}

const pb::ServerMessage& StateStream::controller_status(const LoopState& st,
                                                        const std::string& command_client,
                                                        const std::string& estop_from) {
  pb::ControllerStatus& cs = *status_->mutable_controller_status();
  clear_keeping_loop(cs);
  fill_controller_status(config_, st, command_client, cs, estop_from);
  return *status_;
}

}  // namespace armlab::controller
