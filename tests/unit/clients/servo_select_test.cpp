// Which servo a command-line name or ID means (armlab/host/clients/servo_select.hpp).
#include "armlab/host/clients/servo_select.hpp"

#include <gtest/gtest.h>

#include "armlab/common/error.hpp"

namespace armlab::host {
namespace {

ArmConfig config() {
  return load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
}

TEST(ServoSelect, AJointMeansItsDrivingServoAndAServoNameOrIdItself) {
  const ArmConfig c = config();
  EXPECT_EQ(select_servo(c, "waist", "reboot"), 1);
  EXPECT_EQ(select_servo(c, "shoulder", "reboot"), 2);  // not its shadow, 3
  EXPECT_EQ(select_servo(c, "shoulder_shadow", "reboot"), 3);
  EXPECT_EQ(select_servo(c, "elbow", "reboot"), 4);
  EXPECT_EQ(select_servo(c, "gripper", "reboot"), 7);
  EXPECT_EQ(select_servo(c, "4", "reboot"), 4);
  EXPECT_EQ(select_servo(c, "7", "reboot"), 7);
}

TEST(ServoSelect, AnythingElseIsRefusedNamingTheValueAndListingTheValidOnes) {
  const ArmConfig c = config();
  for (const std::string bad : {"knee", "Elbow", "9", "0", "256", "4x", "", " 4", "-1"}) {
    try {
      (void)select_servo(c, bad, "reboot");
      ADD_FAILURE() << "'" << bad << "' accepted";
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind("reboot: ", 0), 0U) << m;
      EXPECT_NE(m.find(bad), std::string::npos) << m;
      EXPECT_NE(m.find("joints: waist, shoulder, elbow, wrist_angle, wrist_rotate, gripper"),
                std::string::npos)
          << m;
      EXPECT_NE(m.find("servos: 1 waist, 2 shoulder, 3 shoulder_shadow, 4 elbow"),
                std::string::npos)
          << m;
    }
  }
}

}  // namespace
}  // namespace armlab::host
