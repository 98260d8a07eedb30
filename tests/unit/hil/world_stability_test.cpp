// The workspace twin's support and stability rules: real shapes under a block, the centre
// of mass of everything above each support, and topples that land clear of neighbours.
#include <gtest/gtest.h>

#include <cstdlib>
#include <random>

#include "armlab/hil/world.hpp"
#include "world_test_support.hpp"

namespace armlab::hil {
namespace {

Block shape(int id, Shape s, double x, double y, double size, double yaw = 0) {
  Block b = cube(id, x, y, 0, yaw, size);
  b.shape = s;
  b.pose.translation().z() = b.half_extents().z();
  return b;
}

// The scene of the bug report: a blue 25 mm cube set at (218.5, 300, 38) mm on a red 38 mm
// cube at (200, 300) beside a green 38 mm cube at (245, 300). It used to topple to
// (241.4, 300, 12.5) mm, 20 mm into the green one; its footprint reaches over both tops, so
// it bridges them and stands.
TEST(WorldStability, ABlockOverTwoLevelNeighboursBridgesThemAndNeverEndsInsideOne) {
  World w(config(), board());
  w.load({cube(1, 0.200, 0.300, 0, 0, kLargeBlock, Colour::kRed),
          cube(2, 0.245, 0.300, 0, 0, kLargeBlock, Colour::kGreen),
          cube(3, 0.2185, 0.300, 0.038, 0, kSmallBlock, Colour::kBlue)});
  EXPECT_EQ(first_overlap(w), "");
  const BlockTruth blue = truth_of(w.truth(), 3);
  EXPECT_EQ(blue.level, 1) << describe(w);
  EXPECT_EQ(blue.support, 1) << "the red one holds its centre best" << describe(w);
  EXPECT_NEAR(blue.block.pose.translation().x(), 0.2185, 1e-9) << describe(w);
  EXPECT_NEAR(blue.block.pose.translation().z(), 0.038 + 0.0125, 1e-9) << describe(w);
}

// The same block with the green one lower: over the red one's edge it lands on the green
// one's top, beside the red one.
TEST(WorldStability, AToppledBlockLandsOnALowerNeighbour) {
  World w(config(), board());
  w.load({cube(1, 0.200, 0.300, 0, 0, kLargeBlock), cube(2, 0.240, 0.300, 0, 0, kSmallBlock),
          cube(3, 0.2185, 0.300, 0.038, 0, kSmallBlock)});
  EXPECT_EQ(first_overlap(w), "");
  const BlockTruth blue = truth_of(w.truth(), 3);
  EXPECT_EQ(blue.support, 2) << describe(w);
  EXPECT_NEAR(blue.block.pose.translation().z(), 0.025 + 0.0125, 1e-9) << describe(w);
  // Just past the red one's face (x 219 mm), over the green one's with the margin to spare.
  EXPECT_GE(blue.block.pose.translation().x() - 0.0125, 0.219 - 1e-9) << describe(w);
  EXPECT_LT(blue.block.pose.translation().x(), 0.240 + 0.0125 - World::kSupportMargin)
      << describe(w);
}

// With a taller neighbour close beside, the block has no room to fall: it leans on it,
// above the red one's top and never inside the neighbour.
TEST(WorldStability, AToppleTowardATallerNeighbourLeansOnIt) {
  World w(config(), board());
  w.load({cube(1, 0.200, 0.300, 0, 0, kLargeBlock), cube(2, 0.258, 0.300, 0, 0, 0.050),
          cube(3, 0.2185, 0.300, 0.038, 0, kSmallBlock)});
  EXPECT_EQ(first_overlap(w), "");
  const BlockTruth blue = truth_of(w.truth(), 3);
  EXPECT_EQ(blue.support, 1) << describe(w);
  EXPECT_NEAR(blue.block.pose.translation().z(), 0.038 + 0.0125, 1e-9) << describe(w);
  EXPECT_LT(blue.block.pose.translation().x() + 0.0125, 0.258 - 0.025 + 1e-3) << describe(w);
}

// Four 25 mm cubes, each 8 mm further out than the one below (each over its support, which
// holds it alone with 3.5 mm to spare), whose load above the bottom one leans 16 mm out:
// it falls. Offset 3 mm each, the tower stands.
TEST(WorldStability, ALeaningTowerFallsWhenTheLoadAboveABlockIsNotOverIt) {
  for (const double offset : {0.003, 0.008}) {
    World w(config(), board());
    std::vector<Block> tower;
    for (int k = 0; k < 4; ++k)
      tower.push_back(cube(k + 1, 0.0 + offset * k, 0.30, 0.025 * k, 0, kSmallBlock));
    w.load(tower);
    EXPECT_EQ(first_overlap(w), "") << "offset " << offset;
    int highest = 0;
    for (const BlockTruth& t : w.truth()) highest = std::max(highest, t.level);
    if (offset < 0.005) {
      EXPECT_EQ(highest, 3) << "offset " << offset << describe(w);
      EXPECT_NEAR(truth_of(w.truth(), 4).block.pose.translation().x(), 3 * offset, 1e-9);
    } else {
      EXPECT_LT(highest, 3) << "offset " << offset << describe(w);
      EXPECT_EQ(truth_of(w.truth(), 1).level, 0) << describe(w);
      EXPECT_NEAR(truth_of(w.truth(), 1).block.pose.translation().x(), 0.0, 1e-9)
          << "the bottom block stays" << describe(w);
    }
  }
}

// A counterweight: a block leaning out with one on it leaning back stands; the same block
// alone does not.
TEST(WorldStability, ACounterweightHoldsABlockThatAloneWouldFall) {
  World w(config(), board());
  // 18.5 mm out on a 38 mm cube (its face ends 1 mm short of the margin), and one 17.5 mm
  // back on it: their centre of mass is 9.5 mm out.
  w.load({cube(1, 0.0, 0.30, 0, 0, kLargeBlock), cube(2, 0.0185, 0.30, 0.038, 0, kLargeBlock),
          cube(3, 0.001, 0.30, 0.076, 0, kLargeBlock)});
  EXPECT_EQ(truth_of(w.truth(), 3).level, 2) << describe(w);
  EXPECT_EQ(truth_of(w.truth(), 2).level, 1) << describe(w);
  World alone(config(), board());
  alone.load({cube(1, 0.0, 0.30, 0, 0, kLargeBlock), cube(2, 0.0185, 0.30, 0.038, 0, kLargeBlock)});
  EXPECT_EQ(truth_of(alone.truth(), 2).level, 0) << describe(alone);
}

// A 38 mm cube across two 25 mm cubes 10 mm apart rests on both.
TEST(WorldStability, ABlockBridgingTwoSupportsStands) {
  World w(config(), board());
  w.load({cube(1, -0.0175, 0.30, 0, 0, kSmallBlock), cube(2, 0.0175, 0.30, 0, 0, kSmallBlock),
          cube(3, 0.0, 0.30, 0.025, 0, kLargeBlock)});
  EXPECT_EQ(truth_of(w.truth(), 3).level, 1) << describe(w);
  EXPECT_NEAR(truth_of(w.truth(), 3).block.pose.translation().z(), 0.025 + 0.019, 1e-9);
  EXPECT_EQ(first_overlap(w), "");
}

// A cube over a 38 mm cylinder, semicircle or arch: inside the bounding box always, over the
// real top face or not.
TEST(WorldStability, ABlockIsSupportedByTheShapeUnderItNotItsBoundingBox) {
  struct Case {
    Shape under;
    double dx, dy;  // [m] the cube's centre from the shape's body origin
    bool stands;
  };
  const Case cases[] = {
      {Shape::kCylinder, 0.005, 0.005, true},     // 7 mm from the axis, radius 19
      {Shape::kCylinder, 0.015, 0.015, false},    // 21 mm out, within the 38 mm square
      {Shape::kSemicircle, 0.0, 0.005, true},     // 14.5 mm from the flat face's middle
      {Shape::kSemicircle, 0.015, 0.007, false},  // 22 mm out, within the 38 x 19 box
      {Shape::kArch, 0.015, 0.007, true},         // flat top: anywhere over its rectangle
  };
  for (const Case& c : cases) {
    World w(config(), board());
    const double x = 0.10, y = 0.30;
    w.load({shape(1, c.under, x, y, kLargeBlock), cube(2, x + c.dx, y + c.dy, 0.038)});
    const BlockTruth top = truth_of(w.truth(), 2);
    EXPECT_EQ(top.level, c.stands ? 1 : 0)
        << to_string(c.under) << " dx " << c.dx << " dy " << c.dy << describe(w);
    if (c.stands) {
      EXPECT_NEAR(top.block.pose.translation().x(), x + c.dx, 1e-9) << to_string(c.under);
    }
  }
}

// Randomised: blocks dropped one at a time from above onto a seeded board, landing and
// toppling where they fall; after every drop no two blocks overlap and every block rests on
// what is under it. SEEDS=n raises the count.
TEST(WorldStability, DroppedBlocksNeverEndInsideOneAnother) {
  const int seeds = std::getenv("SEEDS") != nullptr ? std::atoi(std::getenv("SEEDS")) : 150;
  int stacked = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    std::mt19937 rng(static_cast<unsigned>(seed));
    std::uniform_real_distribution<double> x(-0.06, 0.06), y(0.24, 0.36), yaw(-kPi, kPi);
    std::vector<Block> blocks;
    for (int k = 0; k < 14; ++k) {
      const double size = rng() % 2 == 0 ? kSmallBlock : kLargeBlock;
      blocks.push_back(cube(k + 1, x(rng), y(rng), 0.30, yaw(rng), size));
      World w(config(), board());
      ASSERT_NO_THROW(w.load(blocks)) << "seed " << seed << " block " << k + 1;
      const std::string o = first_overlap(w);
      ASSERT_EQ(o, "") << "seed " << seed << " after dropping block " << k + 1;
      blocks.clear();
      for (const BlockTruth& t : w.truth()) {
        if (t.off_board) continue;
        ASSERT_LT(t.block.pose.translation().z(), 0.29) << "seed " << seed << describe(w);
        stacked += t.level > 0 ? 1 : 0;
        blocks.push_back(t.block);
      }
      // The settled board loads again unchanged: it was at rest.
      World again(config(), board());
      again.load(blocks);
      for (const BlockTruth& t : again.truth()) {
        const Eigen::Vector3d moved =
            t.block.pose.translation() - truth_of(w.truth(), t.block.id).block.pose.translation();
        ASSERT_LT(moved.norm(), 1e-9) << "seed " << seed << " block " << t.block.id << describe(w)
                                      << "\nreloaded:" << describe(again);
      }
    }
  }
  EXPECT_GT(stacked, seeds) << "the drops stacked blocks";
}

}  // namespace
}  // namespace armlab::hil
