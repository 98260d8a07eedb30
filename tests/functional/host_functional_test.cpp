// armlab-host as a process against armlab-controller and armlab-hil: ground truth from the
// emulator, put through FK, scores where the tool really went.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <thread>

#include "armlab/common/kinematics.hpp"
#include "support/controller_fixture.hpp"

namespace armlab::test {
namespace {

using namespace std::chrono_literals;

class HostTest : public ControllerTest {
 protected:
  std::vector<std::string> host_args(std::vector<std::string> rest) {
    std::vector<std::string> a{"--config", std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml",
                               "--controller", "127.0.0.1:" + std::to_string(port_)};
    a.insert(a.end(), rest.begin(), rest.end());
    return a;
  }
  int run_host(std::vector<std::string> rest, std::chrono::milliseconds timeout = 20s) {
    ChildProcess p(ARMLAB_HOST_EXE, host_args(std::move(rest)));
    const auto rc = p.wait_exit(timeout);
    last_output_ = p.output();
    return rc ? *rc : -1;
  }
  // The emulated tool point in the world frame [m], from ground truth and FK.
  Eigen::Vector3d tool() {
    const auto q = truth();
    kin::JointAngles a{};
    for (std::size_t j = 0; j < a.size(); ++j) a[j] = q[j];
    return kin_.fk_world(a).translation();
  }
  kin::ArmKinematics kin_{load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml")};
  std::string last_output_;
};

TEST_F(HostTest, MovePosePutsTheEmulatedToolWithinAMillimetre) {
  const std::vector<std::array<double, 3>> targets{
      {0, 250, 60}, {-150, 200, 30}, {180, 150, 100}, {100, 300, 20}};
  for (const auto& t : targets) {
    ASSERT_EQ(run_host({"move", "--pose", std::to_string(t[0]), std::to_string(t[1]),
                        std::to_string(t[2]), "90", "0"}),
              0)
        << last_output_;
    std::this_thread::sleep_for(50ms);
    const Eigen::Vector3d at = tool() * 1e3;
    const double err = (at - Eigen::Vector3d(t[0], t[1], t[2])).norm();
    EXPECT_LT(err, 1.0) << "target (" << t[0] << ", " << t[1] << ", " << t[2] << ") mm, tool at ("
                        << at.transpose() << ") mm";
  }
}

TEST_F(HostTest, AnUnreachablePoseIsRefusedWithTheReason) {
  EXPECT_EQ(run_host({"move", "--pose", "0", "700", "30", "90", "0"}), 1);
  EXPECT_EQ(last_output_.find("SUCCEEDED"), std::string::npos);
}

TEST_F(HostTest, TeachByHandThenRepeatThreeCyclesPassesEveryWaypoint) {
  TempDir dir;
  const std::string file = dir.path() + "/taught.yaml";
  // Given a person moving the arm through three poses with torque off
  ChildProcess teach(ARMLAB_HOST_EXE, host_args({"teach", file}));
  ASSERT_TRUE(teach.wait_for_line("teach: torque off", 10s)) << teach.output();
  const std::vector<std::array<double, 3>> poses{
      {0.4, -0.2, 0.6}, {-0.5, 0.1, 0.3}, {0.2, 0.3, -0.1}};  // waist, shoulder, elbow
  std::vector<Eigen::Vector3d> taught;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    hil_control_->back_drive("waist", poses[i][0], 2.0);
    hil_control_->back_drive("shoulder", poses[i][1], 2.0);
    hil_control_->back_drive("elbow", poses[i][2], 2.0);
    hil_control_->back_drive("wrist_angle", 0.8, 2.0);
    std::this_thread::sleep_for(1200ms);
    taught.push_back(tool());
    ASSERT_TRUE(teach.write_stdin("w\n"));
    ASSERT_TRUE(teach.wait_for_line("teach: waypoint " + std::to_string(i), 5s)) << teach.output();
    if (i == 1) {
      ASSERT_TRUE(teach.write_stdin("close\n"));
    }
  }
  ASSERT_TRUE(teach.write_stdin("q\n"));
  const auto rc = teach.wait_exit(10s);
  ASSERT_TRUE(rc && *rc == 0) << teach.output();
  // When the recording is repeated three times with torque on
  ChildProcess repeat(ARMLAB_HOST_EXE, host_args({"repeat", file, "--cycles", "3"}));
  std::vector<double> nearest(taught.size(), 1e9);
  std::vector<int> passes(taught.size(), 0);
  std::vector<bool> inside(taught.size(), false);
  std::optional<int> done;
  const auto start = std::chrono::steady_clock::now();
  while (!(done = repeat.wait_exit(10ms)) && std::chrono::steady_clock::now() - start < 60s) {
    const Eigen::Vector3d p = tool();
    for (std::size_t i = 0; i < taught.size(); ++i) {
      const double d = (p - taught[i]).norm();
      nearest[i] = std::min(nearest[i], d);
      if (!inside[i] && d < 1e-3) {
        inside[i] = true;
        ++passes[i];
      } else if (inside[i] && d > 5e-3) {
        inside[i] = false;
      }
    }
  }
  ASSERT_TRUE(done && *done == 0) << repeat.output();
  // Then every taught waypoint was passed within 1 mm, once per cycle
  for (std::size_t i = 0; i < taught.size(); ++i) {
    EXPECT_LT(nearest[i], 1e-3) << "waypoint " << i << ": nearest " << nearest[i] * 1e3 << " mm";
    EXPECT_GE(passes[i], i == 0 ? 2 : 3) << "waypoint " << i << " passed " << passes[i] << " times";
  }
  EXPECT_NE(repeat.output().find("repeat: gripper close"), std::string::npos) << repeat.output();
  EXPECT_NE(repeat.output().find("cycle 3 of 3"), std::string::npos) << repeat.output();
}

}  // namespace
}  // namespace armlab::test
