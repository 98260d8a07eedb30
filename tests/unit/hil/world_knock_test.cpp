// The workspace twin's knocks: every link of the arm and the held block push the blocks they
// pass through; a placing from above is not a knock.
#include <gtest/gtest.h>

#include <cstdlib>
#include <random>

#include "armlab/common/arm_solids.hpp"
#include "armlab/hil/world.hpp"
#include "world_test_support.hpp"

namespace armlab::hil {
namespace {

double open_angle() {
  return config()
      .joints[static_cast<std::size_t>(config().joint_index(config().gripper.joint))]
      .upper;
}

// The wrist and the gripper body (not the fingers) swung sideways into a block knock it
// out of their way: the tool horizontal 30 mm above the board, the block under the link,
// the waist turning onto it.
TEST(WorldKnock, TheWristAndGripperBodyKnockABlockTheySwingInto) {
  host::InverseKinematics ik(config());
  World probe(config(), board());
  host::IkTarget target =
      host::world_to_base_target(probe.kinematics(), {0.0, 0.30, 0.03}, 0.0, 0.0);
  target.fold_cube_symmetry = true;
  const auto solved = ik.solve(target, kin::JointAngles{});
  ASSERT_FALSE(solved.solutions.empty());
  const kin::JointAngles q = solved.solutions.front().q;
  const double finger = config().finger_offset(open_angle()) - config().gripper.pad_thickness;
  const auto solids = kin::arm_solids(probe.kinematics(), q, finger);
  for (const std::size_t link : {std::size_t{4}, std::size_t{5}}) {
    const kin::Solid& s = solids[link];
    double below = 0;
    for (int k = 0; k < 3; ++k) below += s.half_extents[k] * std::abs(s.pose.linear()(2, k));
    const double lowest = s.pose.translation().z() - below;
    ASSERT_LT(lowest, 0.020) << "link " << link << " is not low enough to test";
    World w(config(), board());
    const Eigen::Vector3d c = s.pose.translation();
    w.load({cube(1, c.x(), c.y(), 0)});
    // From 0.3 rad away to the pose, 2 mrad a step.
    for (double d = 0.3; d >= 0; d -= 0.002) {
      kin::JointAngles qq = q;
      qq[0] += d;
      w.step(qq, open_angle());
    }
    const BlockTruth t = truth_of(w.truth(), 1);
    EXPECT_EQ(w.events().knocks, 1U) << "link " << link << describe(w);
    const Eigen::Vector3d p = t.block.pose.translation();
    EXPECT_GT((p - Eigen::Vector3d(c.x(), c.y(), 0.0125)).norm(), 0.010)
        << "link " << link << describe(w);
    EXPECT_NEAR(p.z(), 0.0125, 1e-9) << "link " << link;
    // Clear of every link at the end.
    const auto now = kin::arm_solids(w.kinematics(), w.arm_joints(), finger);
    for (std::size_t k = 0; k + 2 < now.size(); ++k) {
      EXPECT_FALSE(obb_overlap(now[k].pose, now[k].half_extents, t.block.pose,
                               t.block.half_extents().array() - 5e-4))
          << "link " << link << " still overlaps it: link " << k << describe(w);
    }
  }
}

// A block carried low across a stack knocks its top block off; the block under it, below
// the carried one, stays. Lowered onto that block from above, the carried one is placed on
// it, not knocking it.
TEST(WorldKnock, AHeldBlockCarriedLowKnocksTheTopOffAStackAndIsPlacedWithoutAKnock) {
  World w(config(), board());
  w.load({cube(1, 0.15, 0.20, 0), cube(2, 0.0, 0.25, 0), cube(3, 0.0, 0.25, 0.025)});
  Arm arm(w);
  arm.move_to({0.15, 0.20, 0.10}, 0);
  arm.move_to({0.15, 0.20, 0.0125}, 0);
  arm.close();
  ASSERT_TRUE(w.held().has_value());
  arm.move_to({0.15, 0.20, 0.10}, 0);
  // Its bottom 40 mm above the board, 10 mm below the stack's top; the fingers above it.
  arm.move_to({0.08, 0.25, 0.0525}, 0);
  arm.move_to({-0.10, 0.25, 0.0525}, 0);
  EXPECT_EQ(w.events().knocks, 1U) << describe(w);
  EXPECT_EQ(truth_of(w.truth(), 3).level, 0) << "the top came off" << describe(w);
  const Eigen::Vector3d under = truth_of(w.truth(), 2).block.pose.translation();
  EXPECT_LT((under - Eigen::Vector3d(0.0, 0.25, 0.0125)).norm(), 1e-9) << describe(w);
  EXPECT_EQ(first_overlap(w), "");
  // Back over the stack's bottom block and down onto it, pressing 1 mm in.
  arm.move_to({0.0, 0.25, 0.08}, 0);
  arm.move_to({0.0, 0.25, 0.025 + 0.0125 - 0.001}, 0);
  arm.open();
  EXPECT_EQ(w.events().knocks, 1U) << describe(w);
  EXPECT_EQ(truth_of(w.truth(), 1).level, 1) << describe(w);
  EXPECT_EQ(truth_of(w.truth(), 1).support, 2) << describe(w);
  EXPECT_EQ(first_overlap(w), "");
}

// Randomised: the gripper sweeps low to and fro through seeded boards of cubes, stacked up
// to 3 high; after every step of the world no two blocks overlap. SEEDS=n raises the count.
TEST(WorldKnock, SweepsThroughClutterNeverLeaveBlocksInsideOneAnother) {
  const int seeds = std::getenv("SEEDS") != nullptr ? std::atoi(std::getenv("SEEDS")) : 12;
  std::uint64_t knocks = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    SceneSpec spec;
    spec.blocks = 14;
    spec.max_stack = 3;
    spec.stack_share = 0.5;
    spec.touch_share = 0.5;
    spec.x_min = -0.2;
    spec.x_max = 0.2;
    spec.y_min = 0.15;
    spec.y_max = 0.35;
    World w(config(), board());
    w.load(generate_scene(board(), spec, static_cast<std::uint64_t>(seed)));
    Arm arm(w);
    int steps = 0;
    std::string first;
    arm.on_step = [&] {
      ++steps;
      if (first.empty()) {
        const std::string o = first_overlap(w);
        if (!o.empty()) first = "step " + std::to_string(steps) + ": " + o;
      }
    };
    std::mt19937 rng(static_cast<unsigned>(seed));
    std::uniform_real_distribution<double> x(-0.2, 0.2), y(0.15, 0.33), z(0.01, 0.06);
    for (int move = 0; move < 6; ++move) {
      try {
        arm.move_to({x(rng), y(rng), z(rng)}, 0.3 * move);
      } catch (const Error&) {
        continue;  // a point beyond reach: the move stops where the reach ends
      }
      ASSERT_EQ(first, "") << "seed " << seed << " move " << move;
    }
    knocks += w.events().knocks;
  }
  EXPECT_GT(knocks, static_cast<std::uint64_t>(seeds)) << "the sweeps knocked blocks";
}

}  // namespace
}  // namespace armlab::hil
