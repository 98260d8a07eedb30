// Analytic inverse kinematics: FK of every solution reproduces the target, the reasons for
// unreachable targets, the pitch search and the cube's roll symmetry.
#include "armlab/host/motion/ik.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "armlab/common/error.hpp"

namespace armlab::host {
namespace {

using kin::JointAngles;
using kin::kArmJoints;

constexpr double kHalfPi = kPi / 2;

const ArmConfig& config() {
  static const ArmConfig c = load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  return c;
}

double wrap(double a) {
  double w = std::remainder(a, 2 * kPi);
  if (w <= -kPi) w += 2 * kPi;
  return w;
}

// Pitch and roll of a tool rotation as ik.hpp defines them, about the azimuth alpha of the
// target point: R = Rz(alpha) * Ry(pitch) * Rx(alpha + pi/2 - roll). `off_plane` is how far
// R is from that form (0 for every pose this arm can take).
struct Grasp {
  double pitch, roll, off_plane;
};
Grasp grasp_of(const Eigen::Matrix3d& r, double alpha) {
  const Eigen::Vector3d u(std::cos(alpha), std::sin(alpha), 0.0);
  const Eigen::Vector3d x = r.col(0);
  const double pitch = std::atan2(-x.z(), x.dot(u));
  const Eigen::Matrix3d ref = (Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()))
                                  .toRotationMatrix();
  const Eigen::Matrix3d m = ref.transpose() * r;  // a rotation about x
  const double turn = std::atan2(m(2, 1), m(1, 1));
  return {pitch, wrap(alpha + kHalfPi - turn), std::abs(m(0, 0) - 1.0) + m.col(0).tail<2>().norm()};
}

IkTarget target_of(const Eigen::Isometry3d& pose) {
  const Eigen::Vector3d p = pose.translation();
  const Grasp g = grasp_of(pose.linear(), std::atan2(p.y(), p.x()));
  return {p, g.pitch, g.roll};
}

JointAngles random_configuration(std::mt19937& rng) {
  JointAngles q{};
  for (std::size_t j = 0; j < kArmJoints; ++j) {
    std::uniform_real_distribution<double> u(config().joints[j].lower, config().joints[j].upper);
    q[j] = u(rng);
  }
  return q;
}

double joint_distance(const JointAngles& a, const JointAngles& b) {
  double worst = 0;
  for (std::size_t j = 0; j < kArmJoints; ++j) worst = std::max(worst, std::abs(wrap(a[j] - b[j])));
  return worst;
}

bool within_limits(const JointAngles& q) {
  for (std::size_t j = 0; j < kArmJoints; ++j) {
    if (q[j] < config().joints[j].lower || q[j] > config().joints[j].upper) return false;
  }
  return true;
}

std::string error_of(const InverseKinematics& ik, const IkTarget& t) {
  try {
    (void)ik.solve(t, JointAngles{});
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Ik, EverySolutionReproducesRandomReachableTargets) {
  // Given targets made by FK of random configurations inside the limits, above the board.
  const kin::ArmKinematics fk(config());
  const InverseKinematics ik(config());
  const int count =
      std::getenv("ARMLAB_IK_CASES") ? std::atoi(std::getenv("ARMLAB_IK_CASES")) : 100000;
  std::mt19937 rng(20240550);
  double worst_position = 0, worst_pitch = 0, worst_roll = 0, worst_original = 0;
  long solutions = 0;
  for (int n = 0; n < count;) {
    const JointAngles original = random_configuration(rng);
    const Eigen::Isometry3d pose = fk.fk(original);
    if (pose.translation().z() < 0) continue;
    ++n;
    const IkTarget target = target_of(pose);
    const double alpha = std::atan2(target.position.y(), target.position.x());
    ASSERT_LT(grasp_of(pose.linear(), alpha).off_plane, 1e-9) << "the chain's orientation form";
    const JointAngles current = random_configuration(rng);

    // When solved.
    const IkResult result = ik.solve(target, current);

    // Then every solution reaches the target within the limits, ranked by cost, and the
    // original configuration is one of them.
    ASSERT_FALSE(result.solutions.empty()) << "case " << n;
    ASSERT_FALSE(result.pitch_adjusted);
    double nearest_original = 1e9;
    for (std::size_t i = 0; i < result.solutions.size(); ++i) {
      const IkSolution& s = result.solutions[i];
      const Eigen::Isometry3d got = fk.fk(s.q);
      const Grasp g = grasp_of(got.linear(), alpha);
      const double e_pos = (got.translation() - target.position).norm();
      const double e_pitch = std::abs(wrap(g.pitch - target.pitch));
      const double e_roll = std::abs(wrap(g.roll - target.roll));
      worst_position = std::max(worst_position, e_pos);
      worst_pitch = std::max(worst_pitch, e_pitch);
      worst_roll = std::max(worst_roll, e_roll);
      ASSERT_LT(e_pos, 1e-6) << "case " << n << " solution " << i << ": position off by " << e_pos
                             << " m";
      ASSERT_LT(e_pitch, 1e-6) << "case " << n << " solution " << i << ": pitch " << g.pitch
                               << " vs " << target.pitch;
      ASSERT_LT(e_roll, 1e-6) << "case " << n << " solution " << i << ": roll " << g.roll << " vs "
                              << target.roll;
      ASSERT_TRUE(within_limits(s.q)) << "case " << n << " solution " << i;
      ASSERT_EQ(s.waist_flipped, std::abs(wrap(s.q[0] - alpha)) > kHalfPi);
      if (i > 0) {
        ASSERT_LE(result.solutions[i - 1].cost, s.cost);
      }
      nearest_original = std::min(nearest_original, joint_distance(s.q, original));
    }
    worst_original = std::max(worst_original, nearest_original);
    ASSERT_LT(nearest_original, 1e-6) << "case " << n << ": the original configuration is missing";
    solutions += static_cast<long>(result.solutions.size());
  }
  std::printf(
      "[ ik ] %d targets, %.2f solutions each; worst: position %.3g m, pitch %.3g rad, "
      "roll %.3g rad, original %.3g rad\n",
      count, static_cast<double>(solutions) / count, worst_position, worst_pitch, worst_roll,
      worst_original);
}

TEST(Ik, TheCurrentConfigurationRanksFirst) {
  const kin::ArmKinematics fk(config());
  const InverseKinematics ik(config());
  std::mt19937 rng(7);
  for (int n = 0; n < 1000;) {
    const JointAngles q = random_configuration(rng);
    const Eigen::Isometry3d pose = fk.fk(q);
    if (pose.translation().z() < 0) continue;
    ++n;
    const IkResult result = ik.solve(target_of(pose), q);
    ASSERT_LT(joint_distance(result.solutions.front().q, q), 1e-6) << "case " << n;
    ASSERT_LT(result.solutions.front().cost, 1e-6);
  }
}

TEST(Ik, HomeIsForwardAndElbowUp) {
  // Given the home pose's tool point, horizontal, roll pi/2 (wrist_rotate 0 at waist 0).
  const InverseKinematics ik(config());
  const IkResult result = ik.solve({{0.408575, 0, 0.30457}, 0.0, kHalfPi}, JointAngles{});
  const IkSolution& s = result.solutions.front();
  EXPECT_TRUE(s.elbow_up);
  EXPECT_FALSE(s.waist_flipped);
  for (std::size_t j = 0; j < kArmJoints; ++j) EXPECT_NEAR(s.q[j], 0.0, 1e-6) << "joint " << j;
}

TEST(Ik, OnTheWaistAxisTheAzimuthComesFromTheCurrentWaist) {
  const kin::ArmKinematics fk(config());
  const InverseKinematics ik(config());
  const JointAngles current{0.7, 0.0, 0.0, 0.0, 0.0};
  const IkResult result = ik.solve({{0.0, 0.0, 0.12}, kHalfPi, 0.2}, current);
  EXPECT_NE(result.note.find("waist axis"), std::string::npos) << result.note;
  for (const IkSolution& s : result.solutions) {
    EXPECT_LT((fk.fk(s.q).translation() - Eigen::Vector3d(0, 0, 0.12)).norm(), 1e-9);
    EXPECT_NEAR(std::abs(wrap(s.q[0] - 0.7)), s.waist_flipped ? kPi : 0.0, 1e-12);
    EXPECT_NEAR(grasp_of(fk.fk(s.q).linear(), 0.7).roll, 0.2, 1e-9);
  }
}

TEST(Ik, DownwardRollIsTheYawOfTheFingersClosingDirection) {
  // Given a block at some yaw, grasped straight down.
  const kin::ArmKinematics fk(config());
  const InverseKinematics ik(config());
  for (const double yaw : {-2.5, -0.7, 0.0, 0.4, 1.2, 3.0}) {
    const IkTarget t{{0.25, -0.12, 0.02}, kHalfPi, yaw};
    for (const IkSolution& s : ik.solve(t, JointAngles{}).solutions) {
      // Then the tool's y axis, along which the fingers close, is horizontal at that yaw.
      const Eigen::Matrix3d r = fk.fk(s.q).linear();
      EXPECT_NEAR(r(2, 0), -1.0, 1e-9) << "pointing down";
      EXPECT_NEAR(r(2, 1), 0.0, 1e-9);
      EXPECT_NEAR(wrap(std::atan2(r(1, 1), r(0, 1)) - yaw), 0.0, 1e-9) << "yaw " << yaw;
      // And the header's formula holds.
      EXPECT_NEAR(wrap(s.q[0] - s.q[4] + kHalfPi - yaw), 0.0, 1e-9);
    }
  }
}

TEST(Ik, TargetsJustOutsideTheWorkspaceSayWhy) {
  const InverseKinematics ik(config());
  const double h = 0.10457, tool = 0.158575, reach = ik.max_reach();
  EXPECT_NEAR(reach, std::hypot(0.05, 0.2) + 0.2, 1e-12);

  // Horizontal, at shoulder height: the wrist 1 mm past full stretch, then 1 mm short of it.
  const std::string far = error_of(ik, {{reach + tool + 0.001, 0, h}, 0.0, 0.0});
  EXPECT_NE(far.find("beyond reach: wrist 0.4072 m from the shoulder, at most 0.4062 m"),
            std::string::npos)
      << far;
  EXPECT_NO_THROW((void)ik.solve({{reach + tool - 0.001, 0, h}, 0.0, 0.0}, JointAngles{}));
  // Diagonal too: reach does not depend on the azimuth.
  const double r = reach + tool + 0.001;
  EXPECT_NE(error_of(ik, {{-r * 0.6, r * 0.8, h}, 0.0, 0.0}).find("beyond reach"),
            std::string::npos);

  // Below the board (1 mm tolerance), and just inside the tolerance.
  const std::string below = error_of(ik, {{0.25, 0.05, -0.002}, kHalfPi, 0.0});
  EXPECT_NE(below.find("below the board: z -0.0020 m"), std::string::npos) << below;
  EXPECT_NO_THROW((void)ik.solve({{0.25, 0.05, -0.0005}, kHalfPi, 0.0}, JointAngles{}));

  // Wrist 30 mm from the shoulder: reachable in length, but the elbow would fold past its
  // upper limit (1.6232 rad) in every candidate.
  const std::string folded = error_of(ik, {{0.03 + tool, 0, h}, 0.0, 0.0});
  EXPECT_NE(folded.find("no configuration inside the joint limits: elbow 1.671"), std::string::npos)
      << folded;
  EXPECT_NE(folded.find("exceeds upper limit 1.6232 rad (forward, elbow up)"), std::string::npos)
      << folded;
  // At 45 mm it fits.
  EXPECT_NO_THROW((void)ik.solve({{0.045 + tool, 0, h}, 0.0, 0.0}, JointAngles{}));

  // Nonsense is refused at the door.
  EXPECT_NE(error_of(ik, {{std::nan(""), 0, 0.1}, 0.0, 0.0}).find("not finite"), std::string::npos);
}

TEST(Ik, NearestPitchTiltsAFarGraspOffVertical) {
  // Given a block 45 cm out: straight down the wrist would be 0.458 m from the shoulder.
  const kin::ArmKinematics fk(config());
  const InverseKinematics ik(config());
  const IkTarget down{{0.36, 0.27, 0.019}, kHalfPi, 0.3};
  EXPECT_NE(error_of(ik, down).find("beyond reach"), std::string::npos);

  // When asked for the nearest pitch within 60 degrees of vertical.
  const JointAngles current{0.0, -1.80, 1.55, 0.8, 0.0};
  const IkResult result = ik.solve_nearest_pitch(down, current, kPi / 3);

  // Then a tilted grasp is found, said so, and is as steep as the workspace allows.
  std::printf("[ ik ] %s\n", result.note.c_str());
  EXPECT_TRUE(result.pitch_adjusted);
  EXPECT_LT(result.pitch_used, kHalfPi - 0.05);
  EXPECT_GT(result.pitch_used, kHalfPi - kPi / 3);
  EXPECT_NE(result.note.find("beyond reach"), std::string::npos) << result.note;
  EXPECT_NE(result.note.find("toward horizontal"), std::string::npos) << result.note;
  ASSERT_FALSE(result.solutions.empty());
  const double alpha = std::atan2(down.position.y(), down.position.x());
  for (const IkSolution& s : result.solutions) {
    const Eigen::Isometry3d got = fk.fk(s.q);
    EXPECT_LT((got.translation() - down.position).norm(), 1e-6);
    EXPECT_NEAR(grasp_of(got.linear(), alpha).pitch, result.pitch_used, 1e-9);
    EXPECT_NEAR(wrap(grasp_of(got.linear(), alpha).roll - down.roll), 0.0, 1e-9);
  }
  IkTarget steeper = down;
  steeper.pitch = result.pitch_used + 2e-4;
  EXPECT_THROW((void)ik.solve(steeper, current), Error) << "not the nearest pitch";

  // A reachable target keeps its pitch; too small a range still says why.
  const IkResult near = ik.solve_nearest_pitch({{0.25, 0.0, 0.02}, kHalfPi, 0.0}, current, 0.5);
  EXPECT_FALSE(near.pitch_adjusted);
  EXPECT_DOUBLE_EQ(near.pitch_used, kHalfPi);
  try {
    (void)ik.solve_nearest_pitch(down, current, 0.05);
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("beyond reach"), std::string::npos) << e.what();
  }
}

TEST(Ik, CubeSymmetryPicksTheRollNearestTheCurrentWristRotate) {
  const kin::ArmKinematics fk(config());
  const InverseKinematics ik(config());
  IkTarget t{{0.28, 0.09, 0.019}, kHalfPi, 1.2, true};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int n = 0; n < 200; ++n) {
    t.roll = u(rng);
    JointAngles current{0.3, -0.5, 0.4, 1.6, u(rng)};
    const IkResult result = ik.solve(t, current);
    for (const IkSolution& s : result.solutions) {
      // The chosen roll is one of the four equivalent ones ...
      const double k = (s.roll - t.roll) / kHalfPi;
      EXPECT_NEAR(k, std::round(k), 1e-9);
      // ... achieved (the fingers close at that yaw) ...
      const Eigen::Matrix3d r = fk.fk(s.q).linear();
      EXPECT_NEAR(wrap(std::atan2(r(1, 1), r(0, 1)) - s.roll), 0.0, 1e-9);
      // ... and no other equivalent wrist_rotate inside the limits is nearer the current one.
      for (int m = 0; m < 4; ++m) {
        const double other = wrap(s.q[0] + kHalfPi - (t.roll + m * kHalfPi));
        if (std::abs(other) > config().joints[4].upper) continue;
        EXPECT_LE(std::abs(s.q[4] - current[4]), std::abs(other - current[4]) + 1e-12)
            << "roll " << t.roll << " current " << current[4];
      }
      // Away from the joint's ends (where it cannot wrap) that is within pi/4.
      if (std::abs(current[4]) < 3 * kPi / 4 - 0.01) {
        EXPECT_LE(std::abs(s.q[4] - current[4]), kPi / 4 + 1e-9);
      }
    }
  }
  // Without folding, the roll is taken as given even if the wrist must turn far.
  t.roll = 0.0;
  t.fold_cube_symmetry = false;
  const JointAngles current{0.0, 0.0, 0.0, 0.0, 2.5};
  for (const IkSolution& s : ik.solve(t, current).solutions) EXPECT_DOUBLE_EQ(s.roll, 0.0);
}

}  // namespace
}  // namespace armlab::host
