// armlab-hil and armlab-controller as real processes on a pty and loopback TCP.
#pragma once

#include "armlab/host/clients/controller_client.hpp"
#include "controller.pb.h"
#include "hil.pb.h"
#include "support/hil_fixture.hpp"

namespace armlab::test {

// The controller under test: this build's (ARMLAB_CONTROLLER_EXE), or the program that
// $ARMLAB_CONTROLLER_UNDER_TEST names, which runs another build of it with the same
// arguments (scripts/test-qemu: the aarch64 cross build under qemu-user).
inline std::string controller_exe() {
  const char* other = std::getenv("ARMLAB_CONTROLLER_UNDER_TEST");
  return other != nullptr && *other != '\0' ? std::string(other)
                                            : std::string(ARMLAB_CONTROLLER_EXE);
}

class ControllerTest : public ::testing::Test {
 protected:
  void SetUp() override { start(); }
  // The controller stops cleanly on SIGTERM, before the emulator it talks to.
  void TearDown() override {
    if (controller_) HilProcess::expect_clean_exit(*controller_, "armlab-controller");
  }

  void start(std::vector<std::string> hil_args = {},
             std::vector<std::string> controller_args = {}) {
    hil_ = std::make_unique<HilProcess>(std::move(hil_args));
    std::vector<std::string> args{"--config", std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml",
                                  "--port",   hil_->link,
                                  "--listen", "127.0.0.1:0"};
    args.insert(args.end(), controller_args.begin(), controller_args.end());
    controller_ = std::make_unique<ChildProcess>(controller_exe(), args);
    const auto l =
        controller_->wait_for_line("armlab-controller: listening ", std::chrono::seconds(15));
    if (!l)
      throw std::runtime_error("armlab-controller did not start; output:\n" +
                               controller_->output());
    port_ = static_cast<std::uint16_t>(std::stoi(l->substr(l->rfind(':') + 1)));
    hil_control_ = std::make_unique<host::HilClient>("127.0.0.1", hil_->control_port);
    config_ = load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  }

  std::unique_ptr<host::ControllerClient> connect(const std::string& name = "test",
                                                  bool command = true) {
    return std::make_unique<host::ControllerClient>("127.0.0.1", port_, name, command);
  }
  // Ground-truth joint angles [rad] in chain order (from the joint's driving servo).
  std::vector<double> truth() {
    const auto st = hil_control_->state();
    std::vector<double> q(config_.joints.size(), 0.0);
    for (std::size_t j = 0; j < config_.joints.size(); ++j) {
      for (const auto& s : st.servos()) {
        if (s.id() == config_.joints[j].servo_ids.front()) q[j] = s.joint_position();
      }
    }
    return q;
  }
  std::vector<double> truth_velocity() {
    const auto st = hil_control_->state();
    std::vector<double> v(config_.joints.size(), 0.0);
    for (std::size_t j = 0; j < config_.joints.size(); ++j) {
      for (const auto& s : st.servos()) {
        if (s.id() == config_.joints[j].servo_ids.front()) v[j] = s.joint_velocity();
      }
    }
    return v;
  }

  std::unique_ptr<HilProcess> hil_;
  std::unique_ptr<ChildProcess> controller_;
  std::unique_ptr<host::HilClient> hil_control_;
  std::uint16_t port_ = 0;
  ArmConfig config_;
};

}  // namespace armlab::test
