// A servo's streamed health in words (armlab/host/clients/servo_health.hpp): the Hardware Error
// Status bits by the Dynamixel decoder's names, the servo named from the arm description.
#include "armlab/host/clients/servo_health.hpp"

#include <gtest/gtest.h>

#include "armlab/dxl/protocol.hpp"
#include "controller.pb.h"

namespace armlab::host {
namespace {

namespace pb = armlab::controller::v1;

ArmConfig config() {
  return load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
}

TEST(ServoHealth, EachHardwareErrorBitHasTheEManualsName) {
  using namespace dxl::hw_error;
  EXPECT_TRUE(hardware_error_names(0).empty());
  EXPECT_EQ(hardware_error_names(kInputVoltage), std::vector<std::string>{"input voltage"});
  EXPECT_EQ(hardware_error_names(kOverheating), std::vector<std::string>{"overheating"});
  EXPECT_EQ(hardware_error_names(kMotorEncoder), std::vector<std::string>{"motor encoder"});
  EXPECT_EQ(hardware_error_names(kElectricalShock), std::vector<std::string>{"electrical shock"});
  EXPECT_EQ(hardware_error_names(kOverload), std::vector<std::string>{"overload"});
  EXPECT_EQ(hardware_error_names(kOverload | kOverheating | 0x02),
            (std::vector<std::string>{"bit 1", "overheating", "overload"}));
}

TEST(ServoHealth, AnOverloadedElbowIsNamedWithItsTemperatureAndVoltage) {
  pb::ServoHealth h;
  h.set_id(4);
  h.set_temperature(47);
  h.set_voltage(12.1);
  h.set_hardware_error(dxl::hw_error::kOverload);
  h.set_responding(true);
  const ServoHealthReport r = servo_health(config(), h);
  EXPECT_EQ(r.name, "elbow");
  EXPECT_EQ(r.joint, "elbow");
  EXPECT_EQ(r.errors, std::vector<std::string>{"overload"});
  const std::string line = describe(r);
  for (const char* part :
       {"servo 4 elbow", "responding", "47 C", "12.1 V", "hardware error: overload"})
    EXPECT_NE(line.find(part), std::string::npos) << "'" << part << "' not in: " << line;
}

TEST(ServoHealth, ASilentServoShowsItsMissesAndValuesNotReadYetAsDashes) {
  pb::ServoHealth h;
  h.set_id(3);
  h.set_responding(false);
  h.set_consecutive_misses(25);
  const std::string line = describe(servo_health(config(), h));
  for (const char* part :
       {"servo 3 shoulder_shadow", "NOT RESPONDING (25 misses)", "- C", "- V", "no hardware error"})
    EXPECT_NE(line.find(part), std::string::npos) << "'" << part << "' not in: " << line;
}

TEST(ServoHealth, AServoTheArmDescriptionLacksIsSaidSoAndBitsAboveEightAreKept) {
  pb::ServoHealth h;
  h.set_id(300);
  h.set_hardware_error(0x100 | dxl::hw_error::kOverload);
  h.set_responding(true);
  const ServoHealthReport r = servo_health(config(), h);
  EXPECT_TRUE(r.name.empty());
  EXPECT_EQ(r.errors, (std::vector<std::string>{"overload", "bit 8"}));
  EXPECT_EQ(servo_label(config(), 9), "servo 9");
  EXPECT_EQ(servo_label(config(), 4), "servo 4 (elbow)");
}

}  // namespace
}  // namespace armlab::host
