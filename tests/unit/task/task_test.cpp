// The task layer's pure parts: the world model's tracking, the room for the open pads, the
// contest plans' choices, and the stack height the arm can reach.
#include <gtest/gtest.h>

#include <cmath>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/arm_solids.hpp"
#include "armlab/host/task/contest_plan.hpp"
#include "armlab/host/task/finger_room.hpp"
#include "armlab/host/task/reach.hpp"
#include "armlab/host/task/tower.hpp"
#include "armlab/host/task/world_model.hpp"

namespace armlab::host::task {
namespace {

using workspace::BlockSize;
using workspace::Colour;

vision::DetectedBlock seen(Colour c, BlockSize s, double x, double y, int level = 0,
                           double yaw = 0) {
  vision::DetectedBlock d;
  d.colour = c;
  d.size = s;
  d.top_centre = Eigen::Vector3d(x, y, (level + 1) * workspace::edge_of(s));
  d.level = level;
  d.yaw = yaw;
  return d;
}

workspace::Board board() {
  return workspace::load_board(workspace::default_board_path());
}

ArmConfig arm() {
  return load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
}

TEST(WorldModel, KeepsABlocksIdWhileItStaysPutAndDropsItWhenItIsGone) {
  WorldModel m(board());
  m.update({seen(Colour::kRed, BlockSize::kSmall, 0.1, 0.2),
            seen(Colour::kBlue, BlockSize::kLarge, -0.1, 0.25)});
  ASSERT_EQ(m.blocks().size(), 2U);
  const int red = m.blocks()[0].id;
  // 4 mm of detection noise: the same block.
  m.update({seen(Colour::kRed, BlockSize::kSmall, 0.104, 0.2),
            seen(Colour::kBlue, BlockSize::kLarge, -0.1, 0.25)});
  ASSERT_NE(m.find(red), nullptr);
  EXPECT_NEAR(m.find(red)->top_centre.x(), 0.104, 1e-9);
  EXPECT_EQ(m.find(red)->seen, 2);
  // A red block 60 mm away is another block; the first is gone.
  m.update({seen(Colour::kRed, BlockSize::kSmall, 0.16, 0.2),
            seen(Colour::kBlue, BlockSize::kLarge, -0.1, 0.25)});
  EXPECT_EQ(m.find(red), nullptr);
  EXPECT_EQ(m.blocks().size(), 2U);
  // Colour and size must agree: a green block where the blue was is new.
  m.update({seen(Colour::kGreen, BlockSize::kLarge, -0.1, 0.25)});
  ASSERT_EQ(m.blocks().size(), 1U);
  EXPECT_EQ(m.blocks()[0].colour, Colour::kGreen);
}

TEST(WorldModel, APlaceIsFreeOnlyClearOfBlocksTagsAndTheBasePlate) {
  WorldModel m(board());
  m.update({seen(Colour::kRed, BlockSize::kLarge, 0.10, 0.20)});
  const double r = 0.025 * 0.7072;
  EXPECT_TRUE(m.is_free({0.10, 0.28}, r, 0.008));
  EXPECT_FALSE(m.is_free({0.10, 0.23}, r, 0.008)) << "30 mm from a 38 mm cube's centre";
  EXPECT_FALSE(m.is_free({0.0, 0.0}, r, 0.008)) << "the base plate";
  EXPECT_FALSE(m.is_free({-0.25, -0.025}, r, 0.008)) << "tag 1";
  EXPECT_FALSE(m.is_free({0.49, 0.2}, r, 0.0)) << "over the board's edge";
  EXPECT_NEAR(m.top_near({0.10, 0.20}, 0.01), 0.038, 1e-9);
  EXPECT_EQ(m.top_near({0.30, 0.30}, 0.01), 0.0);
}

// Squares pack closer than their discs: 45 mm apart two 38 mm cubes square to the axes have
// 7 mm between them (free at 2 mm), though their half-diagonal discs overlap; at 39 mm, or
// with the neighbour turned 45 deg at 45 mm (its corner 8 mm nearer), they do not fit.
TEST(WorldModel, APlaceIsFreeAsASquareWhereItsDiscIsNot) {
  WorldModel m(board());
  m.update({seen(Colour::kRed, BlockSize::kLarge, 0.15, -0.10)});
  const Eigen::Vector2d beside(0.195, -0.10);
  EXPECT_FALSE(m.is_free(beside, 0.038 * 0.7072, 0.002));
  EXPECT_TRUE(m.is_free_square(beside, 0.019, 0.0, 0.002));
  EXPECT_FALSE(m.is_free_square({0.189, -0.10}, 0.019, 0.0, 0.002));
  WorldModel turned(board());
  turned.update({seen(Colour::kRed, BlockSize::kLarge, 0.15, -0.10, 0, kPi / 4)});
  EXPECT_FALSE(turned.is_free_square(beside, 0.019, 0.0, 0.002));
  // The board's edge, the base and the tags as is_free: tag 2 at (250, -25) mm.
  EXPECT_FALSE(m.is_free_square({0.25, -0.03}, 0.019, 0.0, 0.002));
}

TEST(FingerRoom, ANeighbourBesideOnePairOfFacesLeavesTheOtherPair) {
  WorldModel m(board());
  // A 25 mm cube with a neighbour 32 mm away along x: the open pads (inner faces 33 mm from
  // the centre) cannot come down on its x faces, but can on its y faces.
  m.update({seen(Colour::kRed, BlockSize::kSmall, 0.10, 0.20),
            seen(Colour::kBlue, BlockSize::kSmall, 0.132, 0.20)});
  const int target = m.blocks()[0].id;
  const FingerShape f = finger_shape(arm());
  const Eigen::Vector2d at(0.10, 0.20);
  EXPECT_EQ(finger_collisions(m, f, at, 0.0, 0.0125, target), 1);
  EXPECT_EQ(finger_collisions(m, f, at, kPi / 2, 0.0125, target), 0);
  double yaw = 0;
  bool either = true;
  ASSERT_TRUE(choose_pair(m, f, at, 0.0125, target, yaw, either));
  EXPECT_FALSE(either);
  EXPECT_NEAR(yaw, kPi / 2, 1e-12);
  // Boxed in on both axes: no pair has room.
  m.update({seen(Colour::kRed, BlockSize::kSmall, 0.10, 0.20),
            seen(Colour::kBlue, BlockSize::kSmall, 0.132, 0.20),
            seen(Colour::kGreen, BlockSize::kSmall, 0.10, 0.232)});
  EXPECT_FALSE(choose_pair(m, f, at, 0.0125, m.blocks()[0].id, yaw, either));
}

TEST(ContestPlans, PickNSortSendsSmallBlocksLeftAndLargeRightIntoTheNearHalf) {
  WorldModel m(board());
  m.update({seen(Colour::kRed, BlockSize::kSmall, 0.10, 0.20),
            seen(Colour::kBlue, BlockSize::kLarge, -0.12, 0.25),
            seen(Colour::kGreen, BlockSize::kSmall, 0.05, 0.30, 1)});
  PlanOptions o;
  o.fingers = finger_shape(arm());
  auto plan = make_plan(contest::Contest::kPickNSort, 3, m.board(), o);
  EXPECT_FALSE(plan->done(m));
  const auto first = plan->next(m, {});
  ASSERT_TRUE(first);
  // The stacked block first (taken from the top), to the small side.
  EXPECT_EQ(m.find(first->block)->colour, Colour::kGreen) << first->what;
  EXPECT_LT(first->place.surface.x(), 0.0) << first->what;
  EXPECT_LT(first->place.surface.y() + 0.025 * 0.7072, 0.0) << first->what;
  // With the green one skipped, the red one: also left; the blue one goes right.
  const auto second = plan->next(m, {first->block});
  ASSERT_TRUE(second);
  const auto third = plan->next(m, {first->block, second->block});
  ASSERT_TRUE(third);
  EXPECT_EQ(m.find(third->block)->colour, Colour::kBlue) << third->what;
  EXPECT_GT(third->place.surface.x() - 0.019, 0.0) << third->what;
  EXPECT_LT(third->place.surface.y() + 0.038 * 0.7072, 0.0) << third->what;
}

// A large cube with a small one on it (pick 'n stack level 3's pre-stacked boards) is not
// taken while covered: the small one would ride along onto the stack, or fall off.
TEST(ContestPlans, PickNStackLeavesACoveredBlockUntilWhatIsOnItHasGone) {
  WorldModel m(board());
  vision::DetectedBlock on_it = seen(Colour::kOrange, BlockSize::kSmall, 0.104, 0.203, 1);
  on_it.top_centre.z() = 0.038 + 0.025;
  m.update({seen(Colour::kRed, BlockSize::kLarge, 0.10, 0.20), on_it,
            seen(Colour::kViolet, BlockSize::kLarge, -0.12, 0.25)});
  ASSERT_EQ(m.blocks().size(), 3U);
  EXPECT_TRUE(m.covered(m.blocks()[0]));
  EXPECT_FALSE(m.covered(m.blocks()[1]));
  EXPECT_FALSE(m.covered(m.blocks()[2]));
  PlanOptions o;
  o.fingers = finger_shape(arm());
  auto plan = make_plan(contest::Contest::kPickNStack, 3, m.board(), o);
  const auto first = plan->next(m, {});
  ASSERT_TRUE(first);
  EXPECT_EQ(m.find(first->block)->colour, Colour::kViolet) << first->what;
  // The violet one on its site: the small one next (onto it, or aside), not the red under it.
  const Eigen::Vector3d site = first->place.surface;
  m.update({seen(Colour::kRed, BlockSize::kLarge, 0.10, 0.20), on_it,
            seen(Colour::kViolet, BlockSize::kLarge, site.x(), site.y())});
  const auto second = plan->next(m, {});
  ASSERT_TRUE(second);
  EXPECT_EQ(m.find(second->block)->colour, Colour::kOrange) << second->what;
}

TEST(ContestPlans, StackEmHighTakesRedFirstAndOnlyTheNextColourAfter) {
  WorldModel m(board());
  m.update({seen(Colour::kOrange, BlockSize::kLarge, 0.10, 0.20),
            seen(Colour::kRed, BlockSize::kLarge, -0.12, 0.25)});
  PlanOptions o;
  o.fingers = finger_shape(arm());
  auto plan = make_plan(contest::Contest::kStackEmHigh, 1, m.board(), o);
  const auto first = plan->next(m, {});
  ASSERT_TRUE(first);
  EXPECT_EQ(m.find(first->block)->colour, Colour::kRed) << first->what;
  EXPECT_NEAR(first->place.surface.z(), 0.0, 1e-9);
  // Red in place at the site: orange goes on its measured top.
  const Eigen::Vector3d site = first->place.surface;
  m.update({seen(Colour::kOrange, BlockSize::kLarge, 0.10, 0.20),
            seen(Colour::kRed, BlockSize::kLarge, site.x() + 0.002, site.y())});
  const auto second = plan->next(m, {});
  ASSERT_TRUE(second);
  EXPECT_EQ(m.find(second->block)->colour, Colour::kOrange) << second->what;
  EXPECT_NEAR(second->place.surface.z(), 0.038, 1e-9) << second->what;
  EXPECT_NEAR(second->place.surface.x(), site.x() + 0.002, 1e-9) << "on the top as it stands";
}

vision::DetectedBlock shape(workspace::Shape sh, Colour c, double x, double y, int level,
                            double yaw) {
  vision::DetectedBlock d = seen(c, BlockSize::kLarge, x, y, level, yaw);
  d.distractor = true;
  d.shape = sh;
  d.edge_mm = 38.0;
  return d;
}

// Level 3: the small cubes in their stack, the semicircles and arches in one of their own;
// a shape is held across its length and set down turned as the one under it.
TEST(ContestPlans, StackEmHighLevelThreeStacksTheShapesApartFromTheCubes) {
  using workspace::Shape;
  WorldModel m(board());
  auto plan = make_plan(contest::Contest::kStackEmHigh, 3, board());
  m.update({shape(Shape::kSemicircle, Colour::kRed, 0.10, 0.20, 0, 0.4),
            shape(Shape::kArch, Colour::kOrange, -0.05, 0.25, 0, -1.2),
            seen(Colour::kOrange, BlockSize::kSmall, 0.05, 0.30)});
  // No red small cube: the red semicircle starts the shapes' stack.
  const auto first = plan->next(m, {});
  ASSERT_TRUE(first);
  const TrackedBlock* red = m.find(first->block);
  ASSERT_NE(red, nullptr);
  EXPECT_EQ(red->shape, Shape::kSemicircle) << first->what;
  EXPECT_FALSE(first->pick.either_pair) << first->what;
  EXPECT_NEAR(first->pick.yaw, 0.4, 1e-9) << "closing along its length";
  EXPECT_NEAR(first->pick.size, 0.038, 1e-9);
  EXPECT_NE(first->what.find("red semicircle onto the arches"), std::string::npos) << first->what;
  // The red semicircle on the site, turned to 0.1 rad: the orange arch goes on it, turned too.
  const Eigen::Vector3d site = first->place.surface;
  m.update({shape(Shape::kSemicircle, Colour::kRed, site.x(), site.y(), 0, 0.1),
            shape(Shape::kArch, Colour::kOrange, -0.05, 0.25, 0, -1.2),
            seen(Colour::kOrange, BlockSize::kSmall, 0.05, 0.30)});
  const auto second = plan->next(m, {});
  ASSERT_TRUE(second);
  EXPECT_EQ(m.find(second->block)->shape, Shape::kArch) << second->what;
  EXPECT_NEAR(second->place.surface.z(), 0.038, 1e-9) << second->what;
  EXPECT_NEAR(second->place.yaw, 0.1, 1e-9) << second->what;
  EXPECT_FALSE(second->place.either_pair);
  EXPECT_NEAR(second->pick.yaw, -1.2, 1e-9);
  EXPECT_FALSE(plan->done(m));
}

TEST(Reach, TheTallestStackIsBoundedByTheArmAndSideGraspsReachHigher) {
  const ArmConfig a = arm();
  ReachOptions down;
  down.min_pitch = kPi / 2;  // straight down only
  for (double size : {workspace::kSmallBlock, workspace::kLargeBlock}) {
    const StackBound any = highest_stack(a, size);
    const StackBound straight = highest_stack(a, size, down);
    std::cout << "cubes of " << size * 1e3 << " mm: " << any.blocks << " (top " << any.top * 1e3
              << " mm, " << any.distance * 1e3 << " mm from the base, pitch "
              << any.pitch * 180 / kPi << " deg); straight down only " << straight.blocks
              << " (top " << straight.top * 1e3 << " mm at " << straight.distance * 1e3 << " mm)\n";
    EXPECT_GE(any.blocks, straight.blocks);
    EXPECT_GT(straight.blocks, 3);
    // The bound is tight where it was found: one more cube cannot be topped there.
    double pitch = 0;
    EXPECT_TRUE(can_place_on(a, size, (any.blocks - 1) * size, any.distance, {}, pitch));
    EXPECT_FALSE(can_place_on(a, size, any.blocks * size, any.distance, {}, pitch));
    // Never above what the links can reach: shoulder height plus both links and the tool.
    EXPECT_LT(any.top, 0.7);
    // Where the pads hold it: the tool point lower on the cube raises the reach by as much,
    // but lowers the fingers as far toward the stack's top (the pads, 24 mm wide, hang 12 mm
    // under the tool point in a side place): held by its middle is about the best there is.
    for (const double depth : {0.3, 0.6, 0.76}) {
      ReachOptions held = {};
      held.grasp_depth = depth;
      const StackBound b = highest_stack(a, size, held);
      std::cout << "  the tool point " << depth * size * 1e3
                << " mm under the cube's top: " << b.blocks << " (top " << b.top * 1e3 << " mm)\n";
      EXPECT_LE(b.blocks, any.blocks + 1) << "grasp depth " << depth;
    }
  }
}

// To the sky's high places (tower.hpp): each at the pitch its reach analysis found, the pads
// level, the approach and the retreat level toward the base, and no joint move sweeping the
// arm, its fingers or the held cube through the tower standing there.
TEST(Tower, APlaceHighOnTheTowerKeepsThePadsLevelAndTheArmClearOfTheTower) {
  const ArmConfig a = arm();
  CellOptions cell;
  PlanOptions po;
  const StackBound bound = plan_tower(a, 0, cell, po);
  ASSERT_EQ(static_cast<int>(po.tower_pitches.size()), bound.blocks);
  EXPECT_NEAR(po.tower_pitches.front(), kPi / 2, 1e-9) << "the first places straight down";
  EXPECT_LT(po.tower_pitches.back(), 0.5) << "the last from the side";
  const PickPlacePlanner planner(a, cell.motion);
  const kin::ArmKinematics fk(a);
  const double edge = workspace::kSmallBlock;
  for (const int n : {12, 16, bound.blocks - 1}) {
    // A tower of n cubes on the site; a cube taken from the board beyond it, far side.
    const Eigen::Vector3d top(po.tower.x(), po.tower.y(), n * edge);
    PickTarget cube;
    cube.top_centre = {-0.25, 0.12, edge};
    cube.size = edge;
    PlaceTarget on;
    on.surface = top;
    on.level_pads = true;
    on.pitch = po.tower_pitches[static_cast<std::size_t>(n)];
    on.back_out = po.tower_back_out;
    on.keep_out = KeepOut{po.tower, edge / std::sqrt(2.0), top.z()};
    const PickPlacePlan plan = planner.pick_and_place(kin::JointAngles{}, cube, on);
    std::string kinds;
    const PlanStep* release = nullptr;  // the last opening: the place's
    for (const PlanStep& st : plan.steps) {
      kinds += st.label + " ";
      if (st.kind == PlanStep::Kind::kOpen) release = &st;
    }
    EXPECT_NE(kinds.find("approach descend open retreat"), std::string::npos)
        << "n " << n << ": " << kinds;
    // Level pads: wrist_rotate 0 (or a half turn) at the release.
    const double wrist = std::remainder(release->end[4], kPi);
    EXPECT_NEAR(wrist, 0.0, 1e-6) << "n " << n << ": wrist_rotate " << release->end[4];
    const Eigen::Vector3d at = fk.fk_world(release->end).translation();
    EXPECT_LT((at - (top + Eigen::Vector3d(0, 0, edge / 2 + cell.motion.release_clearance))).norm(),
              1e-6)
        << "n " << n << ": released at " << at.transpose();
    // The retreat ends level and back_out nearer the base.
    const Eigen::Vector3d out = fk.fk_world(plan.steps.back().end).translation();
    EXPECT_NEAR(out.z(), at.z(), 1e-4) << "n " << n;
    EXPECT_NEAR(at.head<2>().norm() - out.head<2>().norm(), po.tower_back_out, 1e-4) << "n " << n;
    // No point of any move of the place (after the pick's lift) puts a solid in the tower.
    Eigen::Isometry3d column = Eigen::Isometry3d::Identity();
    column.translation() = Eigen::Vector3d(top.x(), top.y(), top.z() / 2);
    const Eigen::Vector3d half(edge / std::sqrt(2.0) - 0.001, edge / std::sqrt(2.0) - 0.001,
                               top.z() / 2 - 0.001);
    bool placing = false;
    for (const PlanStep& st : plan.steps) {
      placing |= st.kind == PlanStep::Kind::kClose;
      if (!placing || st.kind != PlanStep::Kind::kMove) continue;
      for (const auto& point : st.move.trajectory.points) {
        const kin::JointAngles q = kin::to_joint_angles(point.positions);
        for (const kin::Solid& solid : kin::arm_solids(fk, q, edge / 2))
          ASSERT_FALSE(kin::boxes_overlap(solid.pose, solid.half_extents, column, half))
              << "n " << n << ": " << st.label << " puts the arm in the tower at tool "
              << fk.fk_world(q).translation().transpose();
      }
    }
  }
}

}  // namespace
}  // namespace armlab::host::task
