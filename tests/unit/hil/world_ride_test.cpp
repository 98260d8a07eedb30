// The workspace twin's riders: a block resting on a grasped block rides along while it
// stays over it and the face is not too steep, and otherwise comes off and falls.
#include <gtest/gtest.h>

#include "armlab/hil/world.hpp"
#include "world_test_support.hpp"

namespace armlab::hil {
namespace {

// A 25 mm cube on a 38 mm one, the lower one taken at its middle height.
World two_stack() {
  World w(config(), board());
  w.load({cube(1, 0.15, 0.20, 0, 0, kLargeBlock), cube(2, 0.15, 0.20, 0.038, 0, kSmallBlock)});
  return w;
}

void take_lower(World& w, Arm& arm) {
  arm.move_to({0.15, 0.20, 0.12}, 0);
  arm.move_to({0.15, 0.20, 0.019}, 0);
  arm.close();
  ASSERT_EQ(w.held(), std::optional<int>(1)) << describe(w);
  arm.move_to({0.15, 0.20, 0.15}, 0);
}

TEST(WorldRide, ABlockOnTheHeldBlockRidesAlongAndIsSetDownWithIt) {
  World w = two_stack();
  Arm arm(w);
  take_lower(w, arm);
  arm.move_to({-0.10, 0.25, 0.15}, 0.4);
  const BlockTruth top = truth_of(w.truth(), 2);
  EXPECT_TRUE(top.riding) << describe(w);
  EXPECT_EQ(top.level, -1);
  const Eigen::Vector3d rel =
      top.block.pose.translation() - truth_of(w.truth(), 1).block.pose.translation();
  EXPECT_NEAR(rel.norm(), 0.019 + 0.0125, 1e-6) << "on its top face" << describe(w);
  arm.move_to({-0.10, 0.25, 0.021}, 0.4);
  arm.open();
  const auto t = w.truth();
  EXPECT_EQ(truth_of(t, 1).level, 0) << describe(w);
  EXPECT_EQ(truth_of(t, 2).level, 1) << describe(w);
  EXPECT_EQ(truth_of(t, 2).support, 1) << describe(w);
  EXPECT_NEAR(truth_of(t, 2).block.pose.translation().z(), 0.038 + 0.0125, 1e-9) << describe(w);
  EXPECT_EQ(w.events().topples, 0U);
  EXPECT_EQ(w.events().knocks, 0U);
  EXPECT_EQ(first_overlap(w), "");
}

// Tilting the held block past the friction angle: the rider slides off downhill and falls to
// the board, clear of the held block.
TEST(WorldRide, ARiderSlidesOffWhenTheHeldBlockTiltsTooFar) {
  World w = two_stack();
  Arm arm(w);
  take_lower(w, arm);
  double tilt = 0;
  for (; tilt < 0.6 && truth_of(w.truth(), 2).riding; tilt += 0.01) {
    arm.move_to({0.15, 0.20, 0.15}, 0, kPi / 2 - tilt);
  }
  const BlockTruth top = truth_of(w.truth(), 2);
  EXPECT_FALSE(top.riding) << describe(w);
  EXPECT_GT(tilt, World::kMaxRideTilt - 0.02) << "it rode while the face was shallow";
  EXPECT_LT(tilt, World::kMaxRideTilt + 0.05) << "tilt " << tilt;
  EXPECT_EQ(top.level, 0) << describe(w);
  EXPECT_NEAR(top.block.pose.translation().z(), 0.0125, 1e-9) << describe(w);
  EXPECT_EQ(w.events().topples, 1U);
  EXPECT_EQ(first_overlap(w), "");
  EXPECT_EQ(w.held(), std::optional<int>(1));
}

}  // namespace
}  // namespace armlab::hil
