// The physics twin's world: the generated model, stacks that stand or fall, the arm's
// weight seen as the shoulder servos' current.
#include "armlab/hil/physics/physics_world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "armlab/hil/physics/mjcf.hpp"
#include "physics_fixture.hpp"

namespace armlab::hil::physics {
namespace {

using test::Arm;
using test::shipped_arm;
using test::tower;

constexpr double kGravity = 9.81;  // [m/s^2] as the generated model has it

TEST(PhysicsModel, FingerLinkageFitsTheConfigsSliderCrank) {
  const Arm arm = shipped_arm();
  const FingerPolynomial f = finger_polynomial(arm.config);
  EXPECT_LT(f.max_error, 1e-4) << "worst residual " << f.max_error << " m";
  const JointConfig& g = *arm.config.joint(arm.config.gripper.joint);
  EXPECT_NEAR(f(g.lower), arm.config.gripper.finger_min, 2e-4) << f(g.lower);
  EXPECT_NEAR(f(g.upper), arm.config.gripper.finger_max, 2e-4) << f(g.upper);
}

TEST(PhysicsModel, FingersFollowTheHornThroughTheEquality) {
  const Arm arm = shipped_arm();
  PhysicsWorld world(arm.config, arm.dynamics, {});
  const std::size_t gripper = world.joint_count() - 1;
  world.set_joint_position(gripper, 0.5);
  const double expected = arm.config.finger_offset(0.5);
  EXPECT_NEAR(world.finger_offset(PhysicsWorld::Finger::kLeft), expected, 2e-4);
  EXPECT_NEAR(world.finger_offset(PhysicsWorld::Finger::kRight), expected, 2e-4);
  // Torque on the horn (opening) moves both fingers outward together.
  world.set_joint_torque(gripper, 0.2);
  world.step(0.3);
  const double left = world.finger_offset(PhysicsWorld::Finger::kLeft);
  const double right = world.finger_offset(PhysicsWorld::Finger::kRight);
  const double horn = world.joint_position(gripper);
  EXPECT_GT(horn, 0.6) << "horn " << horn;
  EXPECT_NEAR(left, arm.config.finger_offset(horn), 1e-3) << "left " << left << " horn " << horn;
  EXPECT_NEAR(right, left, 1e-3) << "left " << left << " right " << right;
}

TEST(PhysicsModel, BlockMassComesFromItsVolumeAndWood) {
  const Arm arm = shipped_arm();
  // A 38 mm cube dropped on the board rests at its half height with its weight on it.
  PhysicsWorld world(arm.config, arm.dynamics, {test::cube_at({0.2, 0.3, 0.0195}, 0.038)});
  world.step(0.5);
  double board_push = 0;
  for (const ContactForce& c : world.contacts()) {
    if (c.a.kind == Toucher::Kind::kBoard && c.b.kind == Toucher::Kind::kBlock) {
      board_push += c.force.z();
    } else if (c.b.kind == Toucher::Kind::kBoard && c.a.kind == Toucher::Kind::kBlock) {
      board_push -= c.force.z();
    }
  }
  const double mass = arm.dynamics.blocks.density * std::pow(0.038, 3);
  EXPECT_NEAR(board_push, mass * kGravity, 0.02 * mass * kGravity)
      << "board holds " << board_push << " N, weight " << mass * kGravity << " N";
  EXPECT_NEAR(world.block_pose(0).translation().z(), 0.019, 5e-4)
      << "z " << world.block_pose(0).translation().z();
}

// Volume [m^3] of each shape of edge s as workspace.hpp describes it.
double shape_volume(Shape shape, double s) {
  switch (shape) {
    case Shape::kCylinder:
      return kPi * s * s / 4 * s;
    case Shape::kSemicircle:
      return kPi * s * s / 8 * s;
    case Shape::kArch:
      return s * s / 2 * s - kPi * s * s / 32 * (s / 2);
    case Shape::kCube:
      break;
  }
  return s * s * s;
}

TEST(PhysicsModel, EveryShapeRestsUprightWithItsWeight) {
  const Arm arm = shipped_arm();
  const std::array<Shape, 4> shapes{Shape::kCube, Shape::kCylinder, Shape::kSemicircle,
                                    Shape::kArch};
  constexpr double kSize = 0.038;
  std::vector<Block> blocks;
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    Block b = test::cube_at({-0.2 + 0.1 * static_cast<double>(i), 0.3, 0.0}, kSize);
    b.shape = shapes[i];
    b.pose.translation().z() = b.height() / 2 + 0.001;  // dropped from a millimetre
    blocks.push_back(b);
  }
  PhysicsWorld world(arm.config, arm.dynamics, blocks);
  world.step(1.0);
  std::vector<double> carried(blocks.size(), 0.0);
  for (const ContactForce& c : world.contacts()) {
    if (c.a.kind == Toucher::Kind::kBoard && c.b.kind == Toucher::Kind::kBlock) {
      carried[static_cast<std::size_t>(c.b.block)] += c.force.z();
    }
    if (c.b.kind == Toucher::Kind::kBoard && c.a.kind == Toucher::Kind::kBlock) {
      carried[static_cast<std::size_t>(c.a.block)] -= c.force.z();
    }
  }
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const Eigen::Isometry3d pose = world.block_pose(i);
    const double weight = arm.dynamics.blocks.density * shape_volume(shapes[i], kSize) * kGravity;
    // The round shapes are slices of boxes: their volume within a few per cent.
    EXPECT_NEAR(carried[i], weight, 0.05 * weight)
        << to_string(shapes[i]) << ": board carries " << carried[i] << " N of " << weight;
    EXPECT_GT(pose.linear()(2, 2), 0.9999) << to_string(shapes[i]) << " tilted";
    EXPECT_NEAR(pose.translation().z(), blocks[i].height() / 2, 5e-4)
        << to_string(shapes[i]) << " rests at " << pose.translation().z();
  }
}

struct TowerRun {
  Eigen::Vector3d top_start, top_end;
  double max_drift = 0;  // [m] the top cube's largest distance from its start
};

// A 20-cube tower of 25 mm cubes on the board away from the arm, which holds home.
TowerRun run_tower(double step_share, double seconds) {
  const Arm arm = shipped_arm();
  constexpr double kEdge = 0.025;
  PhysicsWorld world(arm.config, arm.dynamics, tower(20, kEdge, 0.25, 0.25, step_share * kEdge));
  test::ServoRig rig(arm, {});
  TowerRun run;
  run.top_start = world.block_pose(19).translation();
  for (int s = 0; s < static_cast<int>(seconds / 0.1); ++s) {
    rig.run(world, 0.1);
    const double drift = (world.block_pose(19).translation() - run.top_start).norm();
    run.max_drift = std::max(run.max_drift, drift);
  }
  run.top_end = world.block_pose(19).translation();
  std::printf(
      "tower step %.0f %% of an edge, %.0f s: top drifted up to %.4f mm, ends %.4f m "
      "from its start, %.4f m lower\n",
      100 * step_share, seconds, 1e3 * run.max_drift, (run.top_end - run.top_start).norm(),
      run.top_start.z() - run.top_end.z());
  EXPECT_EQ(world.contact_overflows(), 0u);
  return run;
}

TEST(PhysicsWorld, SquareTowerOfTwentyCubesStandsAMinute) {
  const TowerRun run = run_tower(0.0, 60.0);
  EXPECT_LT(run.max_drift, 1e-3) << "top moved up to " << run.max_drift * 1e3 << " mm, ends at "
                                 << run.top_end.transpose() << " from "
                                 << run.top_start.transpose();
}

TEST(PhysicsWorld, LeaningTowerFalls) {
  // Each cube 30 % of an edge further out than the one below: the whole leans out of its base.
  const TowerRun run = run_tower(0.3, 5.0);
  const double height_lost = run.top_start.z() - run.top_end.z();
  EXPECT_GT(height_lost, 0.2) << "top from " << run.top_start.transpose() << " to "
                              << run.top_end.transpose();
  EXPECT_GT((run.top_end - run.top_start).norm(), 0.2)
      << "top moved " << (run.top_end - run.top_start).norm() << " m";
}

TEST(PhysicsWorld, SameInputsGiveTheSameStatesBitForBit) {
  // A falling tower is chaotic: any difference between two runs would grow and show.
  const Arm arm = shipped_arm();
  const std::vector<Block> blocks = tower(8, 0.025, 0.2, 0.3, 0.3 * 0.025);
  PhysicsWorld a(arm.config, arm.dynamics, blocks), b(arm.config, arm.dynamics, blocks);
  test::ServoRig rig_a(arm, {}), rig_b(arm, {});
  rig_a.run(a, 2.0);
  rig_b.run(b, 2.0);
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    EXPECT_EQ(a.block_pose(i).matrix(), b.block_pose(i).matrix()) << "block " << i;
  }
  for (std::size_t j = 0; j < a.joint_count(); ++j) {
    EXPECT_EQ(a.joint_position(j), b.joint_position(j)) << "joint " << j;
  }
  EXPECT_GT((a.block_pose(7).translation() - blocks[7].pose.translation()).norm(), 0.05)
      << "the tower was to fall";
}

// Gravity's torque [N m] about the shoulder axis with every joint at zero, from the URDF
// masses and centres of mass alone: sum of m g x over the links past the shoulder, x the
// centre of mass's distance forward of the shoulder axis (link frames align with the base
// at home).
double shoulder_gravity_torque(const Arm& arm) {
  const auto& origins = arm.config.kinematics.joint_origins;
  const double shoulder_x = origins[1].position[0];
  double torque = 0;
  const auto add = [&](const LinkInertial& l, double frame_x, int count) {
    torque += count * l.mass * kGravity * (frame_x + l.origin[0] + l.com[0] - shoulder_x);
  };
  add(arm.dynamics.link("upper_arm_link"), origins[1].position[0], 1);
  add(arm.dynamics.link("forearm_link"), origins[2].position[0], 1);
  add(arm.dynamics.link("wrist_link"), origins[3].position[0], 1);
  const double gripper_x = origins[4].position[0];
  for (const char* part : {"gripper_link", "gripper_prop_link", "gripper_bar_link"}) {
    add(arm.dynamics.link(part), gripper_x, 1);
  }
  add(arm.dynamics.link("finger_link"), gripper_x, 2);
  return torque;
}

TEST(PhysicsWorld, ShoulderCurrentCarriesTheArmsWeight) {
  // Given the arm stretched out at zero with every servo holding zero,
  const Arm arm = shipped_arm();
  PhysicsWorld world(arm.config, arm.dynamics, {});
  test::ServoRig rig(arm, {});
  // when it has settled,
  rig.run(world, 3.0);
  // then the two shoulder servos together carry gravity's torque: current = torque * 2.3/4.1.
  const double expected_torque = shoulder_gravity_torque(arm);
  const MotorModel& xm = arm.dynamics.motor("XM430-W350");
  const double expected_current = expected_torque * xm.torque_constant_inverse();
  std::size_t shoulder = 0, shadow = 0;
  for (std::size_t k = 0; k < arm.config.servos.size(); ++k) {
    if (arm.config.servos[k].name == "shoulder") shoulder = k;
    if (arm.config.servos[k].name == "shoulder_shadow") shadow = k;
  }
  // The shadow is reversed: its current has the other sign in its own frame.
  const double i_main = rig.drive(shoulder).current(), i_shadow = -rig.drive(shadow).current();
  const double total = std::abs(i_main + i_shadow);
  std::printf("shoulder %.4f A + shadow %.4f A = %.4f A; URDF %.4f N m -> %.4f A; sag %.4f rad\n",
              i_main, i_shadow, total, expected_torque, expected_current, world.joint_position(1));
  EXPECT_NEAR(total, expected_current, 0.15 * expected_current)
      << "shoulder " << i_main << " A + shadow " << i_shadow << " A = " << total
      << " A; URDF torque " << expected_torque << " N m -> " << expected_current << " A; sag "
      << world.joint_position(1) << " rad";
  EXPECT_NEAR(i_main, i_shadow, 0.05 * std::abs(i_main)) << "the two share the load";
  EXPECT_GT(world.joint_position(1), 0.0) << "the arm sags forward under P-only gains";
}

}  // namespace
}  // namespace armlab::hil::physics
