// The workspace twin's physics: grasping, carrying, releasing onto stacks, toppling,
// knocking, and the seeded scene generator.
#include "armlab/hil/world.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "armlab/common/error.hpp"
#include "armlab/host/motion/ik.hpp"
#include "armlab/host/motion/pick_place.hpp"
#include "world_test_support.hpp"

namespace armlab::hil {
namespace {

TEST(World, ACentredGraspHoldsTheBlockAndTheFingersStopAtItsWidth) {
  for (const double size : {kSmallBlock, kLargeBlock}) {
    World w(config(), board());
    w.load({cube(1, 0.15, 0.20, 0, 0.3, size)});
    Arm arm(w);
    arm.move_to({0.15, 0.20, 0.10}, 0.3);
    arm.move_to({0.15, 0.20, size / 2}, 0.3);
    arm.close();
    ASSERT_TRUE(w.held().has_value()) << "size " << size;
    EXPECT_EQ(w.events().grasps, 1U);
    EXPECT_EQ(w.events().knocks, 0U);
    // The pads rest on the faces: their inner faces half the block's width from the centre.
    EXPECT_NEAR(arm.inner(), size / 2, 3e-4) << "size " << size;
    arm.move_to({0.15, 0.20, 0.10}, 0.3);
    const Eigen::Vector3d c = truth_of(w.truth(), 1).block.pose.translation();
    EXPECT_NEAR(c.z(), 0.10, 1e-6);
    EXPECT_EQ(truth_of(w.truth(), 1).level, -1);
  }
}

TEST(World, AnOffsetGraspWithinTheFingersCentresTheBlock) {
  World w(config(), board());
  w.load({cube(1, 0.15, 0.20, 0, 0.0)});
  Arm arm(w);
  arm.move_to({0.15, 0.20, 0.10}, 0);
  // 8 mm off along the closing direction (tool y) and 5 mm across the pads (tool z).
  const Eigen::Vector3d closing = w.tool().linear().col(1), across = w.tool().linear().col(2);
  const Eigen::Vector3d at = Eigen::Vector3d(0.15, 0.20, 0.0125) + 0.008 * closing + 0.005 * across;
  arm.move_to(at + Eigen::Vector3d(0, 0, 0.09), 0);
  arm.move_to(at, 0);
  arm.close();
  ASSERT_TRUE(w.held().has_value());
  const Eigen::Vector3d c = truth_of(w.truth(), 1).block.pose.translation();
  const Eigen::Vector3d moved = c - Eigen::Vector3d(0.15, 0.20, 0.0125);
  EXPECT_NEAR(moved.dot(closing), 0.008, 1e-6) << "pushed to the middle of the fingers";
  EXPECT_NEAR(moved.dot(across), 0.0, 1e-6) << "not moved across the pads";
}

TEST(World, AGraspBeyondThePadsMissesAndTheFingersCloseFully) {
  World w(config(), board());
  w.load({cube(1, 0.15, 0.20, 0, 0.0)});
  Arm arm(w);
  arm.move_to({0.15, 0.20, 0.10}, 0);
  // 25 mm off across the pads: they pass beside the block.
  const Eigen::Vector3d across = w.tool().linear().col(2);
  const Eigen::Vector3d at = Eigen::Vector3d(0.15, 0.20, 0.0125) + 0.025 * across;
  arm.move_to(at + Eigen::Vector3d(0, 0, 0.09), 0);
  arm.move_to(at, 0);
  arm.close();
  EXPECT_FALSE(w.held().has_value());
  EXPECT_EQ(w.events().misses, 1U);
  EXPECT_EQ(w.events().knocks, 0U);
  EXPECT_NEAR(arm.inner(), config().gripper.finger_min - config().gripper.pad_thickness, 1e-4);
}

TEST(World, AReleaseOverAStackStaysOnItAndAnOffsetOneTopples) {
  for (const double offset : {0.004, 0.016}) {
    World w(config(), board());
    w.load({cube(1, 0.15, 0.20, 0), cube(2, -0.10, 0.25, 0, 0.2)});
    Arm arm(w);
    arm.move_to({0.15, 0.20, 0.10}, 0);
    arm.move_to({0.15, 0.20, 0.0125}, 0);
    arm.close();
    ASSERT_TRUE(w.held().has_value());
    arm.move_to({0.15, 0.20, 0.10}, 0);
    arm.move_to({-0.10 + offset, 0.25, 0.10}, 0.2);
    arm.move_to({-0.10 + offset, 0.25, 0.025 + 0.0125 + 0.003}, 0.2);
    arm.open();
    EXPECT_FALSE(w.held().has_value());
    const BlockTruth t = truth_of(w.truth(), 1);
    if (offset < 0.01) {
      EXPECT_EQ(t.level, 1) << "offset " << offset;
      EXPECT_EQ(t.support, 2);
      EXPECT_NEAR(t.block.pose.translation().z(), 0.025 + 0.0125, 1e-9);
      EXPECT_EQ(w.events().topples, 0U);
    } else {
      // Its centre of mass 16 mm from the centre of a 25 mm block: over the edge.
      EXPECT_EQ(t.level, 0) << "offset " << offset;
      EXPECT_EQ(w.events().topples, 1U);
      EXPECT_NEAR(t.block.pose.translation().z(), 0.0125, 1e-9);
    }
    EXPECT_EQ(w.events().releases, 1U);
  }
}

TEST(World, AStackOfTenStandsAndReportsItsLevels) {
  World w(config(), board());
  std::vector<Block> blocks;
  for (int k = 0; k < 10; ++k)
    blocks.push_back(cube(k + 1, 0.0, 0.30, 0.025 * k + 0.01, 0.05 * k, kSmallBlock));
  w.load(blocks);
  const auto t = w.truth();
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(truth_of(t, k + 1).level, k);
    EXPECT_NEAR(truth_of(t, k + 1).block.pose.translation().z(), 0.025 * k + 0.0125, 1e-9);
  }
  EXPECT_EQ(w.events().topples, 0U);
}

// A block on a stack whose footprint also overlaps the corner of a neighbour of the same
// height rests on the block under its centre (figures from generated scene 6074, where the
// block used to topple off the neighbour's corner into its own support).
TEST(World, ABlockOverANeighboursCornerRestsOnTheBlockUnderItsCentre) {
  World w(config(), board());
  w.load({cube(1, 0.03578, 0.21279, 0.0, 0.7341), cube(2, 0.01884, 0.23157, 0.0, 0.734),
          cube(5, 0.01978, 0.22971, 0.025, 0.598)});
  const auto t = w.truth();
  const auto& top = truth_of(t, 5);
  EXPECT_EQ(top.level, 1);
  EXPECT_EQ(top.support, 2);
  EXPECT_NEAR(top.block.pose.translation().x(), 0.01978, 1e-9);
  EXPECT_NEAR(top.block.pose.translation().y(), 0.22971, 1e-9);
  EXPECT_NEAR(top.block.pose.translation().z(), 0.0375, 1e-9);
  EXPECT_EQ(w.events().topples, 0U);
}

TEST(World, AFingerPushedIntoABlockKnocksItAside) {
  World w(config(), board());
  w.load({cube(1, 0.15, 0.20, 0)});
  Arm arm(w);
  arm.close();  // closed fingers, then down onto the block's edge
  EXPECT_EQ(w.events().misses, 1U);
  arm.move_to({0.15, 0.21, 0.10}, kPi / 2);
  arm.move_to({0.15, 0.21, 0.005}, kPi / 2);
  EXPECT_EQ(w.events().knocks, 1U);
  // Pushed the shortest way out of the finger's way: just clear of it, still on the board.
  const Eigen::Vector3d c = truth_of(w.truth(), 1).block.pose.translation();
  EXPECT_GT(std::hypot(c.x() - 0.15, c.y() - 0.20), 0.001) << "moved " << c.transpose();
  EXPECT_NEAR(c.z(), 0.0125, 1e-9);
  EXPECT_FALSE(w.held().has_value());
}

TEST(World, ScenesRejectOverlapsAndBlocksOffTheBoard) {
  World w(config(), board());
  try {
    w.load({cube(1, 0.1, 0.2, 0), cube(2, 0.11, 0.2, 0)});
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("block 2 overlaps block 1"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(w.load({cube(1, 0.9, 0.2, 0)}), Error);
  EXPECT_NO_THROW(w.load({cube(1, 0.1, 0.2, 0), cube(2, 0.1 + 0.0251, 0.2, 0)}));  // touching
}

TEST(SceneGenerator, SeededScenesAreValidRepeatableAndStackUpToTheLimit) {
  SceneSpec spec;
  spec.blocks = 12;
  spec.max_stack = 4;
  spec.stack_share = 0.5;
  spec.distractors = 2;
  int highest = 0;
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    const auto blocks = generate_scene(board(), spec, seed);
    ASSERT_EQ(blocks.size(), 14U);
    EXPECT_EQ(scene_to_yaml(blocks), scene_to_yaml(generate_scene(board(), spec, seed)));
    World w(config(), board());
    ASSERT_NO_THROW(w.load(blocks)) << "seed " << seed;
    for (const BlockTruth& t : w.truth()) {
      EXPECT_LE(t.level, 3) << "seed " << seed;
      highest = std::max(highest, t.level);
      EXPECT_GE(t.level, 0) << "seed " << seed;
    }
    EXPECT_EQ(w.events().topples, 0U) << "seed " << seed;
  }
  EXPECT_EQ(highest, 3) << "no scene stacked four high";
  EXPECT_NE(scene_to_yaml(generate_scene(board(), spec, 1)),
            scene_to_yaml(generate_scene(board(), spec, 2)));
}

// The message of generate_scene's refusal of `spec`, or "" when it made a scene.
std::string scene_refusal(const SceneSpec& spec) {
  try {
    (void)generate_scene(board(), spec, 1);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(SceneGenerator, UpToTheLimitEverySeedPlacesAboveItTheRequestIsRefusedNamingIt) {
  // Given the most objects a random scene may hold, of the larger cubes, some stacked
  SceneSpec full;
  full.blocks = kMaxSceneObjects - 8;
  full.distractors = 8;
  full.sizes = {kLargeBlock};
  full.max_stack = 3;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const auto blocks = generate_scene(board(), full, seed);
    EXPECT_EQ(blocks.size(), static_cast<std::size_t>(kMaxSceneObjects)) << "seed " << seed;
  }
  // When one more is asked for, or far more, then it is refused naming the limit
  SceneSpec more = full;
  more.blocks += 1;
  const std::string m = scene_refusal(more);
  EXPECT_NE(m.find("57 blocks and 8 distractors are more than the limit of 64 objects"),
            std::string::npos)
      << m;
  more.blocks = 1000000;
  EXPECT_NE(scene_refusal(more).find("limit of 64"), std::string::npos) << scene_refusal(more);
  // And so are stacks, sizes and shares outside their ranges
  SceneSpec bad;
  bad.max_stack = 11;
  EXPECT_NE(scene_refusal(bad).find("max_stack 11 is outside 1..10"), std::string::npos)
      << scene_refusal(bad);
  bad = SceneSpec{};
  bad.sizes = {0.025, 5.0};
  EXPECT_NE(scene_refusal(bad).find("block size 5.000000 m is outside"), std::string::npos)
      << scene_refusal(bad);
  bad = SceneSpec{};
  bad.touch_share = std::nan("");
  EXPECT_NE(scene_refusal(bad).find("must be within 0..1"), std::string::npos)
      << scene_refusal(bad);
}

TEST(SceneFiles, RoundTripAndErrorsNameTheField) {
  SceneSpec spec;
  spec.blocks = 5;
  const auto blocks = generate_scene(board(), spec, 7);
  const auto back = parse_scene(scene_to_yaml(blocks), "scene");
  ASSERT_EQ(back.size(), blocks.size());
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    EXPECT_EQ(back[i].id, blocks[i].id);
    EXPECT_EQ(back[i].colour, blocks[i].colour);
    EXPECT_LT((back[i].pose.translation() - blocks[i].pose.translation()).norm(), 1e-9);
  }
  try {
    (void)parse_scene("blocks:\n  - {id: 1, colour: pink, size: 0.025, x: 0, y: 0.2}\n", "s.yaml");
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("s.yaml: blocks[0].colour: 'pink' is not a colour"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace armlab::hil
