// Forward kinematics: the two parameterisations agree, and known poses match hand values.
#include "armlab/common/kinematics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace armlab::kin {
namespace {

const ArmConfig& config() {
  static const ArmConfig c = load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  return c;
}

// The arm folded in its x-z plane by hand: shoulder, elbow and wrist_angle pitch about +y
// (positive tips the forearm down), lengths from the URDF joint origins.
Eigen::Vector3d planar_tool(const JointAngles& q) {
  const auto rot = [](double a, double x, double z) {
    return Eigen::Vector2d(x * std::cos(a) + z * std::sin(a), -x * std::sin(a) + z * std::cos(a));
  };
  Eigen::Vector2d p(0.0, 0.10457);
  p += rot(q[1], 0.05, 0.2);
  p += rot(q[1] + q[2], 0.2, 0.0);
  p += rot(q[1] + q[2] + q[3], 0.158575, 0.0);
  return {p.x() * std::cos(q[0]), p.x() * std::sin(q[0]), p.y()};
}

TEST(Kinematics, HomeIsTheUrdfToolPoint) {
  const ArmKinematics k(config());
  const JointAngles home{};
  for (const auto& t : {k.fk_poe(home), k.fk_dh(home)}) {
    EXPECT_NEAR((t.translation() - Eigen::Vector3d(0.408575, 0, 0.30457)).norm(), 0.0, 1e-12);
    EXPECT_NEAR((t.linear() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
  }
}

TEST(Kinematics, SleepMatchesTheHandComputedChain) {
  const ArmKinematics k(config());
  const JointAngles sleep{0.0, -1.80, 1.55, 0.8, 0.0};
  const Eigen::Vector3d expected = planar_tool(sleep);
  EXPECT_NEAR(expected.x(), 0.12284, 1e-4) << "hand value";
  EXPECT_NEAR(expected.z(), 0.07441, 1e-4) << "hand value";
  EXPECT_NEAR((k.fk_poe(sleep).translation() - expected).norm(), 0.0, 1e-9)
      << k.fk_poe(sleep).translation().transpose();
  EXPECT_NEAR((k.fk_dh(sleep).translation() - expected).norm(), 0.0, 1e-9);
  // The gripper then points down-forward at shoulder + elbow + wrist = 0.55 rad below level.
  EXPECT_NEAR(to_rpy(k.fk(sleep).linear()).pitch, 0.55, 1e-9);
}

TEST(Kinematics, DhAndProductOfExponentialsAgreeOver10000Configurations) {
  const ArmKinematics k(config());
  std::mt19937 rng(550);
  double worst_p = 0, worst_r = 0;
  for (int n = 0; n < 10000; ++n) {
    JointAngles q{};
    for (std::size_t j = 0; j < kArmJoints; ++j) {
      std::uniform_real_distribution<double> u(config().joints[j].lower, config().joints[j].upper);
      q[j] = u(rng);
    }
    const Eigen::Isometry3d a = k.fk_poe(q);
    const Eigen::Isometry3d b = k.fk_dh(q);
    worst_p = std::max(worst_p, (a.translation() - b.translation()).norm());
    worst_r = std::max(worst_r, Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle());
    // And the position agrees with the hand-computed planar chain.
    ASSERT_NEAR((a.translation() - planar_tool(q)).norm(), 0.0, 1e-9) << "configuration " << n;
  }
  EXPECT_LT(worst_p, 1e-5) << "0.01 mm";
  EXPECT_LT(worst_r, 1e-3) << "0.001 rad";
}

TEST(Kinematics, WorldFrameIsTheBaseTurnedNinetyDegrees) {
  const ArmKinematics k(config());
  const Eigen::Vector3d w = k.fk_world(JointAngles{}).translation();
  // Forward from the arm is +y over the board.
  EXPECT_NEAR(w.x(), 0.0, 1e-12);
  EXPECT_NEAR(w.y(), 0.408575, 1e-12);
  EXPECT_NEAR(w.z(), 0.30457, 1e-12);
}

TEST(Kinematics, EulerAnglesRoundTrip) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int n = 0; n < 1000; ++n) {
    const RollPitchYaw e{u(rng), u(rng) / 2.1, u(rng)};
    const Eigen::Matrix3d r = from_rpy(e);
    EXPECT_NEAR((from_rpy(to_rpy(r)) - r).norm(), 0.0, 1e-9);
    const EulerZyz z = to_zyz(r);
    const Eigen::Matrix3d rz = (Eigen::AngleAxisd(z.phi, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(z.theta, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(z.psi, Eigen::Vector3d::UnitZ()))
                                   .toRotationMatrix();
    EXPECT_NEAR((rz - r).norm(), 0.0, 1e-9);
  }
  // Pointing straight down: theta = pi, gimbal lock handled.
  const Eigen::Matrix3d down = from_rpy({0.0, kPi / 2, 0.3});
  const EulerZyz z = to_zyz(down);
  const Eigen::Matrix3d rz = (Eigen::AngleAxisd(z.phi, Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd(z.theta, Eigen::Vector3d::UnitY()) *
                              Eigen::AngleAxisd(z.psi, Eigen::Vector3d::UnitZ()))
                                 .toRotationMatrix();
  EXPECT_NEAR((rz - down).norm(), 0.0, 1e-9);
}

}  // namespace
}  // namespace armlab::kin
