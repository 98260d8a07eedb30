// The arm's link solids (common/arm_solids.hpp): placed by the one ArmKinematics, sized by
// the arm description's link_solids.
#include "armlab/common/arm_solids.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/error.hpp"

namespace armlab::kin {
namespace {

const ArmKinematics& arm() {
  static const ArmKinematics k(load_arm_config(default_config_path()));
  return k;
}

std::string shipped_config_text() {
  std::ifstream in(default_config_path());
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The arm's solids sit where FK puts the links: the fingers straddle fk_world's tool point,
// aligned with the tool frame, their inner faces finger_offset from it.
TEST(ArmSolids, FingersStraddleTheToolPoint) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  for (int trial = 0; trial < 50; ++trial) {
    const kin::JointAngles q{u(rng), u(rng), u(rng), u(rng), u(rng)};
    const double offset = 0.015 + 0.022 * (trial % 5) / 4.0;
    const std::vector<Solid> s = arm_solids(arm(), q, offset);
    ASSERT_EQ(s.size(), kArmSolids);
    const Eigen::Isometry3d tool = arm().fk_world(q);
    for (std::size_t f = 6; f < 8; ++f) {
      const Eigen::Isometry3d tool_from_finger = tool.inverse() * s[f].pose;
      const Eigen::Vector3d c = tool_from_finger.translation();
      const double side = f == 6 ? 1.0 : -1.0;
      EXPECT_NEAR((tool_from_finger.linear() - Eigen::Matrix3d::Identity()).norm(), 0, 1e-9);
      EXPECT_NEAR(side * c.y() - s[f].half_extents.y(), offset, 1e-9)
          << "finger " << f << " inner face, trial " << trial;
      EXPECT_NEAR(c.z(), 0, 1e-9);
      // The tool point is level with the finger along the gripper (within its length).
      EXPECT_LE(std::abs(c.x()), s[f].half_extents.x() + 1e-9) << "trial " << trial;
    }
  }
}

TEST(ArmSolids, LinksFollowTheChain) {
  // At home the links lie along world +y (base +x) at the forearm's height.
  const std::vector<Solid> s = arm_solids(arm(), {0, 0, 0, 0, 0}, 0.03);
  const Eigen::Vector3d forearm = s[3].pose.translation();
  EXPECT_NEAR(forearm.x(), 0, 1e-9);
  EXPECT_NEAR(forearm.y(), 0.15, 1e-9);
  EXPECT_NEAR(forearm.z(), 0.30457, 1e-9);
  // Waist +90 deg swings the forearm to world -x; the base stays.
  const std::vector<Solid> t = arm_solids(arm(), {kPi / 2, 0, 0, 0, 0}, 0.03);
  EXPECT_NEAR(t[3].pose.translation().x(), -0.15, 1e-9);
  EXPECT_NEAR(t[3].pose.translation().y(), 0, 1e-9);
  EXPECT_NEAR((t[0].pose.translation() - s[0].pose.translation()).norm(), 0, 1e-12);
}

TEST(ArmSolids, SizesComeFromTheDescription) {
  // Given the shipped description with the forearm's half width changed
  std::string text = shipped_config_text();
  const std::string from = "forearm:   {overhang: 0.012, half_y: 0.017";
  const std::size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << "the shipped rx200.yaml's forearm line changed";
  text.replace(at, from.size(), "forearm:   {overhang: 0.012, half_y: 0.031");
  const ArmKinematics wide(parse_arm_config(text, "wide.yaml"));
  // When the solids are built at the same pose
  const std::vector<Solid> a = arm_solids(arm(), {0.3, -0.2, 0.4, 0.1, 0}, 0.02);
  const std::vector<Solid> b = arm_solids(wide, {0.3, -0.2, 0.4, 0.1, 0}, 0.02);
  // Then only the forearm's width differs
  EXPECT_NEAR(a[3].half_extents.y(), 0.017, 1e-12);
  EXPECT_NEAR(b[3].half_extents.y(), 0.031, 1e-12);
  for (std::size_t i = 0; i < kArmSolids; ++i) {
    EXPECT_NEAR((a[i].pose.matrix() - b[i].pose.matrix()).norm(), 0, 1e-12) << "solid " << i;
    if (i != 3) {
      EXPECT_NEAR((a[i].half_extents - b[i].half_extents).norm(), 0, 1e-12) << "solid " << i;
    }
  }
}

TEST(ArmSolids, ABadSizeIsRefusedNamingTheField) {
  std::string text = shipped_config_text();
  const std::string from = "finger:    {length: 0.044";
  const std::size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << "the shipped rx200.yaml's finger line changed";
  text.replace(at, from.size(), "finger:    {length: 0.9");
  try {
    (void)parse_arm_config(text, "bad.yaml");
    FAIL() << "a 0.9 m finger was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("link_solids.finger.length"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace armlab::kin
