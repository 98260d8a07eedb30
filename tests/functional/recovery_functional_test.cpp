// Recovering from faults through armlab-host as a process, against armlab-controller and
// armlab-hil: `state` names a servo's fault, `reboot JOINT` clears a hardware error,
// `clear-fault` leaves FAULT once the servo answers again.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "armlab/dxl/protocol.hpp"
#include "support/controller_fixture.hpp"

namespace armlab::test {
namespace {

using namespace std::chrono_literals;
namespace pb = armlab::controller::v1;

// The line of `text` that begins (after indentation) with `prefix`; empty if none.
std::string line_starting(const std::string& text, const std::string& prefix) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    const auto at = line.find_first_not_of(' ');
    if (at != std::string::npos && line.compare(at, prefix.size(), prefix) == 0) return line;
  }
  return "";
}

class RecoveryTest : public ControllerTest {
 protected:
  // armlab-host with its standard output and standard error together in last_output_.
  int run_host(std::vector<std::string> rest, std::chrono::milliseconds timeout = 20s) {
    std::vector<std::string> a{"--config", std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml",
                               "--controller", "127.0.0.1:" + std::to_string(port_)};
    a.insert(a.end(), rest.begin(), rest.end());
    ChildProcess p(ARMLAB_HOST_EXE, a, true);
    const auto rc = p.wait_exit(timeout);
    last_output_ = p.output();
    return rc ? *rc : -1;
  }
  // Waits until the controller streams servo `id` matching `pred`; false after `timeout`.
  template <typename Pred>
  bool wait_servo(std::uint32_t id, Pred pred, std::chrono::milliseconds timeout = 3s) {
    auto watch = connect("watch", false);
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      const pb::JointState s = watch->next_state(1s);
      for (const pb::ServoHealth& h : s.servos())
        if (h.id() == id && pred(h)) return true;
    }
    return false;
  }
  bool wait_lifecycle(pb::ControllerStatus::Lifecycle want, std::chrono::milliseconds timeout) {
    auto watch = connect("watch", false);
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      if (watch->next_status(1s).lifecycle() == want) return true;
    }
    return false;
  }
  void overload_elbow() {
    ASSERT_EQ(run_host({"torque", "on"}), 0) << last_output_;
    hil_control_->inject_hardware_error(4, dxl::hw_error::kOverload);
    ASSERT_TRUE(wait_servo(4, [](const pb::ServoHealth& h) { return h.hardware_error() != 0; }))
        << "the controller never reported servo 4's hardware error";
  }
  std::string last_output_;
};

TEST_F(RecoveryTest, StateNamesTheOverloadedServoItsJointAndTheBit) {
  // Given an overload latched on servo 4 (the elbow) while the arm holds with torque on
  overload_elbow();
  ASSERT_TRUE(wait_servo(4, [](const pb::ServoHealth& h) {
    return h.temperature() > 0 && h.voltage() > 0;
  })) << "the controller never read servo 4's temperature and voltage";
  // When state is asked for
  ASSERT_EQ(run_host({"state"}), 0) << last_output_;
  // Then servo 4's line names the elbow and the overload, with its temperature and voltage;
  // the other servos report no hardware error
  const std::string elbow = line_starting(last_output_, "servo 4 ");
  EXPECT_NE(elbow.find("elbow"), std::string::npos) << last_output_;
  EXPECT_NE(elbow.find("hardware error: overload"), std::string::npos) << last_output_;
  EXPECT_NE(elbow.find(" C "), std::string::npos) << elbow;
  EXPECT_NE(elbow.find(" V "), std::string::npos) << elbow;
  for (const int id : {1, 2, 3, 5, 6, 7}) {
    const std::string other = line_starting(last_output_, "servo " + std::to_string(id) + " ");
    EXPECT_NE(other.find("no hardware error"), std::string::npos) << last_output_;
  }
  // And --json carries the same as fields
  ASSERT_EQ(run_host({"--json", "state"}), 0) << last_output_;
  const auto j = nlohmann::json::parse(last_output_);
  ASSERT_EQ(j["servos"].size(), 7U) << last_output_;
  bool found = false;
  for (const auto& s : j["servos"]) {
    if (s["id"] != 4) continue;
    found = true;
    EXPECT_EQ(s["name"], "elbow");
    EXPECT_EQ(s["joint"], "elbow");
    EXPECT_EQ(s["hardware_error"], dxl::hw_error::kOverload);
    EXPECT_EQ(s["hardware_errors"], nlohmann::json::array({"overload"}));
    // (Whether it answered the last read: the controller may miss one now and then.)
    EXPECT_TRUE(s["responding"].is_boolean()) << last_output_;
    EXPECT_TRUE(s["consecutive_misses"].is_number()) << last_output_;
    EXPECT_GT(s["temperature_c"].get<double>(), 0) << last_output_;
    EXPECT_GT(s["voltage_v"].get<double>(), 0) << last_output_;
  }
  EXPECT_TRUE(found) << last_output_;
  EXPECT_TRUE(j.contains("fault_reason")) << last_output_;
}

TEST_F(RecoveryTest, RebootElbowClearsItsOverloadAndRestoresTorque) {
  // Given an overload on the elbow's servo, which the emulator's Shutdown has made limp
  overload_elbow();
  // When the elbow is rebooted by its joint name
  ASSERT_EQ(run_host({"reboot", "elbow"}, 30s), 0) << last_output_;
  // Then the command names the servo and prints its health line, without a hardware error
  EXPECT_NE(last_output_.find("reboot: servo 4 (elbow): done"), std::string::npos) << last_output_;
  EXPECT_NE(line_starting(last_output_, "servo 4 ").find("no hardware error"), std::string::npos)
      << last_output_;
  // And state shows no hardware error on servo 4, the emulated servo holds with torque on
  ASSERT_EQ(run_host({"state"}), 0) << last_output_;
  const std::string elbow = line_starting(last_output_, "servo 4 ");
  EXPECT_NE(elbow.find("no hardware error"), std::string::npos) << last_output_;
  EXPECT_NE(last_output_.find("controller ACTIVE"), std::string::npos) << last_output_;
  const auto bus = hil_control_->state();
  for (const auto& s : bus.servos()) {
    if (s.id() != 4) continue;
    EXPECT_EQ(s.hardware_error(), 0U);
    EXPECT_TRUE(s.torque_enabled()) << "torque as before the reboot";
  }
}

TEST_F(RecoveryTest, ClearFaultIsRefusedWhileTheServoIsSilentAndLeavesFaultOnceItAnswers) {
  // Given servo 4 unplugged: the controller misses its reads and goes to FAULT
  ASSERT_EQ(run_host({"torque", "on"}), 0) << last_output_;
  hil_control_->set_silent(4, true);
  ASSERT_TRUE(wait_lifecycle(pb::ControllerStatus::FAULT, 5s)) << "no FAULT";
  ASSERT_EQ(run_host({"state"}), 0) << last_output_;
  EXPECT_NE(last_output_.find("controller FAULT (servo 4 (elbow): no answer for "),
            std::string::npos)
      << last_output_;
  EXPECT_NE(line_starting(last_output_, "servo 4 ").find("NOT RESPONDING"), std::string::npos)
      << last_output_;
  // When clear-fault is sent while it is still silent, then it is refused and FAULT stays
  EXPECT_EQ(run_host({"clear-fault"}), 2) << last_output_;
  EXPECT_NE(last_output_.find("clear-fault: refused"), std::string::npos) << last_output_;
  EXPECT_NE(last_output_.find("controller FAULT"), std::string::npos) << last_output_;
  // When it is plugged back in, then clear-fault is accepted and the arm is active again
  hil_control_->set_silent(4, false);
  // (The loop reads in FAULT too, and ClearFault goes by its last read.)
  ASSERT_TRUE(wait_servo(4, [](const pb::ServoHealth& h) { return h.responding(); }));
  EXPECT_EQ(run_host({"clear-fault"}), 0) << last_output_;
  EXPECT_NE(last_output_.find("clear-fault: accepted"), std::string::npos) << last_output_;
  EXPECT_NE(last_output_.find("controller ACTIVE"), std::string::npos) << last_output_;
}

}  // namespace
}  // namespace armlab::test
