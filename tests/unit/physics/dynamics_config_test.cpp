// The `dynamics:` section of the arm description: read from the shipped file, and refused
// with the key and the value named.
#include "armlab/hil/physics/dynamics_config.hpp"

#include <gtest/gtest.h>

#include <regex>
#include <string>

#include "armlab/common/error.hpp"
#include "armlab/common/yaml_reader.hpp"
#include "physics_fixture.hpp"

namespace armlab::hil::physics {
namespace {

const std::vector<std::string> kJoints{"waist",       "shoulder",     "elbow",
                                       "wrist_angle", "wrist_rotate", "gripper"};

std::string shipped_text() {
  return read_config_file(default_config_path(), "arm description");
}

std::string error_of(const std::string& text) {
  try {
    (void)parse_dynamics(text, "rx200.yaml", kJoints);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(DynamicsConfig, ShippedFileHasTheUrdfInertialsAndServoFigures) {
  const DynamicsConfig d = parse_dynamics(shipped_text(), "rx200.yaml", kJoints);
  EXPECT_DOUBLE_EQ(d.link("forearm_link").mass, 0.258863);
  EXPECT_DOUBLE_EQ(d.link("upper_arm_link").com[2], 0.13943);
  EXPECT_DOUBLE_EQ(d.motor("XM430-W350").stall_torque, 4.1);
  EXPECT_DOUBLE_EQ(d.motor("XL430-W250").stall_current, 1.4);
  EXPECT_NEAR(d.motor("XM430-W350").no_load_speed, 46 * 2 * kPi / 60, 1e-3);
  EXPECT_EQ(d.joints.size(), kJoints.size());
  EXPECT_FALSE(d.elliptic_cones);
  EXPECT_THROW((void)d.motor("XM540-W270"), ConfigError);
}

TEST(DynamicsConfig, ErrorsNameTheKeyAndTheValue) {
  const std::string text = shipped_text();
  const std::string bad_mass = std::regex_replace(
      text, std::regex("forearm_link: +\\{mass: 0.258863"), "forearm_link:      {mass: -2");
  EXPECT_EQ(error_of(bad_mass),
            "rx200.yaml: dynamics.links.forearm_link.mass: -2 is outside 1e-06..100");
  const std::string bad_cone =
      std::regex_replace(text, std::regex("cone: pyramidal"), "cone: round");
  EXPECT_EQ(error_of(bad_cone), "rx200.yaml: dynamics.cone: 'round' is not pyramidal or elliptic");
  const std::string bad_joint =
      std::regex_replace(text, std::regex("\\{joint: elbow, +armature"), "{joint: knee, armature");
  EXPECT_EQ(error_of(bad_joint),
            "rx200.yaml: dynamics.joints[2].joint: 'knee' is not a joint of the arm");
  const std::string no_dynamics = text.substr(0, text.find("\ndynamics:"));
  EXPECT_EQ(error_of(no_dynamics), "rx200.yaml: dynamics: missing field");
}

}  // namespace
}  // namespace armlab::hil::physics
