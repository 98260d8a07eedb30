// A 25 mm cube squeezed between the pads by the gripper servo in PWM mode: held by friction
// through a lift when squeezed hard, slipping out when the squeeze is too weak.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "armlab/common/kinematics.hpp"
#include "armlab/hil/physics/physics_world.hpp"
#include "physics_fixture.hpp"

namespace armlab::hil::physics {
namespace {

using test::Arm;

constexpr double kEdge = 0.025;  // [m]

// Arm angles that put the tool point `height` [m] above the board pitched `pitch` [rad]
// down (a quarter turn: straight down), with the shoulder at `shoulder` [rad]: the elbow
// found by bisection, the wrist making the pitch.
std::vector<double> reach_down(const kin::ArmKinematics& k, double shoulder, double height,
                               double pitch = kPi / 2) {
  double lo = 0.0, hi = 1.6;
  kin::JointAngles q{};
  for (int i = 0; i < 60; ++i) {
    const double elbow = 0.5 * (lo + hi);
    q = {0.0, shoulder, elbow, pitch - shoulder - elbow, 0.0};
    (k.fk_world(q).translation().z() > height ? lo : hi) = elbow;
  }
  return {q[0], q[1], q[2], q[3], q[4], 0.9};  // gripper horn open
}

struct GraspRun {
  double lift = 0;  // [m] how far the tool rose
  double slip = 0;  // [m] how far the cube moved in the tool frame during the lift
  double cube_rise = 0;
  double squeeze = 0;  // [N] pad force before the lift
};

// Close on a cube at `close_pwm`, then hold `hold_pwm` and lift the tool by raising the
// shoulder 0.3 rad (the wrist turning back to keep it pointing down) over one second.
GraspRun grasp_and_lift(double close_pwm, double hold_pwm) {
  const Arm arm = test::shipped_arm();
  const kin::ArmKinematics k(arm.config);
  std::vector<double> q = reach_down(k, 0.4, kEdge / 2 + 0.006);
  const Eigen::Vector3d tool = k.fk_world(kin::to_joint_angles(q)).translation();
  PhysicsWorld world(arm.config, arm.dynamics,
                     {test::cube_at({tool.x(), tool.y(), kEdge / 2}, kEdge)}, {}, q);
  test::ServoRig rig(arm, q, close_pwm);
  rig.run(world, 1.0);
  rig.set_gripper_pwm(hold_pwm);
  rig.run(world, 0.3);
  const auto tool_pose = [&] {
    std::vector<double> now;
    for (std::size_t j = 0; j < world.joint_count(); ++j) now.push_back(world.joint_position(j));
    return k.fk_world(kin::to_joint_angles(now));
  };
  GraspRun run;
  run.squeeze = world.pad_force(PhysicsWorld::Finger::kLeft);
  const Eigen::Isometry3d start = tool_pose();
  const Eigen::Vector3d cube_start = world.block_pose(0).translation();
  const Eigen::Vector3d in_tool_start = start.inverse() * cube_start;
  constexpr int kSteps = 100;
  for (int s = 1; s <= kSteps; ++s) {
    const double f = static_cast<double>(s) / kSteps;
    rig.set_goal(1, q[1] - 0.3 * f);
    rig.set_goal(3, q[3] + 0.3 * f);
    rig.run(world, 0.01);
  }
  rig.run(world, 0.5);
  const Eigen::Isometry3d end = tool_pose();
  const Eigen::Vector3d cube_end = world.block_pose(0).translation();
  run.lift = end.translation().z() - start.translation().z();
  run.slip = (end.inverse() * cube_end - in_tool_start).norm();
  run.cube_rise = cube_end.z() - cube_start.z();
  std::printf(
      "close %.0f hold %.0f PWM: squeeze %.3f N, tool rose %.4f m, cube rose %.4f m, "
      "slip %.4f m\n",
      close_pwm, hold_pwm, run.squeeze, run.lift, run.cube_rise, run.slip);
  return run;
}

TEST(PhysicsGrasp, FirmSqueezeHoldsThroughALift) {
  const GraspRun run = grasp_and_lift(-300, -300);
  EXPECT_GT(run.lift, 0.05) << "tool rose " << run.lift << " m";
  EXPECT_GT(run.squeeze, 1.0) << "pad force " << run.squeeze << " N";
  EXPECT_LT(run.slip, 0.002) << "cube slipped " << run.slip << " m in the pads";
  EXPECT_NEAR(run.cube_rise, run.lift, 0.003) << "cube rose " << run.cube_rise << " m";
}

TEST(PhysicsGrasp, RelaxedSqueezeLetsTheCubeSlipOut) {
  // Closed hard, then an opening effort just above the gripper train's friction (20 PWM is
  // 0.034 N m against 0.02 N m): the squeeze fades during the lift and the cube slides out.
  const GraspRun run = grasp_and_lift(-300, 20);
  EXPECT_GT(run.lift, 0.05) << "tool rose " << run.lift << " m";
  EXPECT_GT(run.slip, 0.02) << "cube slipped only " << run.slip << " m";
  EXPECT_LT(run.cube_rise, 0.5 * run.lift) << "cube rose " << run.cube_rise << " m";
}

TEST(PhysicsGrasp, EffortBelowTheTrainsFrictionNeverCloses) {
  // 0.01 of full PWM gives 0.015 N m, under the gripper joint's 0.02 N m of dry friction.
  const GraspRun run = grasp_and_lift(-0.01 * kFullPwm, -0.01 * kFullPwm);
  EXPECT_LT(run.squeeze, 1e-3) << "pad force " << run.squeeze << " N";
  EXPECT_LT(run.cube_rise, 0.002) << "cube rose " << run.cube_rise << " m";
}

TEST(PhysicsGrasp, FingersPressedIntoTheBoardOverloadTheWrist) {
  // Given the gripper pitched 45 degrees down, its fingertips 5 mm over the board, and the
  // wrist's goal 1 rad further down (the tips would go through the board),
  const Arm arm = test::shipped_arm();
  const kin::ArmKinematics k(arm.config);
  const std::vector<double> above = reach_down(k, 0.4, 0.005, kPi / 4);
  std::vector<double> below = above;
  below[3] += 1.0;
  PhysicsWorld world(arm.config, arm.dynamics, {}, {}, above);
  test::ServoRig rig(arm, below, 0);
  // when the servos press on for 3 s,
  std::size_t wrist = 0;
  for (std::size_t s = 0; s < arm.config.servos.size(); ++s) {
    if (arm.config.servos[s].joint == "wrist_angle") wrist = s;
  }
  double tripped_at = -1, peak_load = 0;
  for (int s = 0; s < 300 && tripped_at < 0; ++s) {
    rig.run(world, 0.01);
    peak_load = std::max(peak_load, std::abs(rig.drive(wrist).load_permille()));
    if (rig.drive(wrist).overloaded()) tripped_at = world.time();
  }
  std::printf("wrist peak load %.0f per mille, tripped at %.3f s\n", peak_load, tripped_at);
  // then its Present Load reaches its maximum and, held there, Overload trips.
  // (1000 at the PWM Limit held still; the wrist still creeps a little against the board.)
  EXPECT_GE(peak_load, 990.0) << "peak load " << peak_load;
  EXPECT_GT(tripped_at, arm.dynamics.motor("XL430-W250").overload_time)
      << "tripped at " << tripped_at << " s";
  EXPECT_LT(tripped_at, 2.5) << "tripped at " << tripped_at << " s";
}

}  // namespace
}  // namespace armlab::hil::physics
