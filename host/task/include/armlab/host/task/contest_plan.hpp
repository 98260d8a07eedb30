// What to do next in a contest, decided afresh from the world model after every look: a
// plan per contest knows the goal (where each kind of block must end), judges from the
// model what already holds, and proposes one move at a time: a block to pick and where to
// put it. Because it reads the board each time rather than remembering what it did, a block
// that landed wrong, toppled or was knocked is simply planned again.
//
// The layouts (docs/contests.md says why they satisfy the rules):
// - pick-n-sort: small blocks to places at x < 0, large at x > 0, in the -y half beside the
//   arm, the nearest free place first; stacked blocks are taken from the top.
// - pick-n-stack: two stacks of three on AprilTags 1 and 2 (beside the arm), larger blocks
//   lower.
// - line-em-up: one line per size at y = -0.12 m, large at x > 0 and small at x < 0, in
//   rainbow order from the arm outwards; each block straight to its colour's place;
//   distractors are left alone unless one stands on a place, and then moved away.
// - stack-em-high: one stack per size in rainbow order (red at the bottom) beside the arm;
//   a block that covers the next colour needed is moved aside first. Level 3: the small
//   cubes' stack, and the semicircles and arches in rainbow order in one of their own where
//   the large stack would stand, each held across its length and set down turned as the
//   shape under it.
// - to-the-sky: one tower of the blocks beside the base, where the arm places highest
//   (reach.hpp: from the side near the top), as many as PlanOptions::blocks.
#pragma once

#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "armlab/common/contests.hpp"
#include "armlab/host/motion/pick_place.hpp"
#include "armlab/host/task/finger_room.hpp"
#include "armlab/host/task/world_model.hpp"

namespace armlab::host::task {

struct Move {
  int block = -1;  // tracked id (WorldModel)
  PickTarget pick;
  PlaceTarget place;
  std::string what;  // "red large to the large side at (150, -100) mm"
};

class ContestPlan {
 public:
  virtual ~ContestPlan() = default;
  // The next move, or nullopt when none is left: the goal holds as far as the model shows,
  // or what is left cannot be done (every candidate is in `skip`).
  [[nodiscard]] virtual std::optional<Move> next(const WorldModel& model,
                                                 const std::set<int>& skip) = 0;
  // Whether the goal holds as far as the model shows.
  [[nodiscard]] virtual bool done(const WorldModel& model) const = 0;
  // "4 of 6 sorted".
  [[nodiscard]] virtual std::string progress(const WorldModel& model) const = 0;
  // Where a stack stands that transits pass by rather than over (to the sky's tower, whose
  // places keep the arm clear of it): its blocks do not raise the transit height.
  [[nodiscard]] virtual std::optional<Eigen::Vector2d> passed_by() const { return std::nullopt; }
};

struct PlanOptions {
  double clearance = 0.008;           // [m] kept between a placed block and its neighbours
  FingerShape fingers;                // a place needs room for the open pads on one pair of faces
  int blocks = 0;                     // to the sky: blocks to stack (0: as many as there are)
  Eigen::Vector2d tower{-0.09, 0.0};  // [m] to the sky: where the tower stands (reach.hpp)
  // [rad] to the sky: the grasp pitch of the place onto a tower of n blocks (n = 0, 1, ...),
  // the straightest clear of the tower (reach.hpp); empty: the planner's own choice.
  std::vector<double> tower_pitches;
  double tower_back_out = 0;  // [m] to the sky: each place's retreat back along the fingers
};

// Throws armlab::Error for a level the contest does not have.
[[nodiscard]] std::unique_ptr<ContestPlan> make_plan(contest::Contest contest, int level,
                                                     const workspace::Board& board,
                                                     PlanOptions options = {});

// Shared by the plans: the pick of a tracked block straight from what was seen.
[[nodiscard]] PickTarget pick_of(const TrackedBlock& b);
// "red large", "violet small".
[[nodiscard]] std::string name_of(const TrackedBlock& b);
// "(150, -100) mm"
[[nodiscard]] std::string mm_xy(const Eigen::Vector2d& xy);
// "(150.0, -100.0, 25.0) mm"
[[nodiscard]] std::string mm_xyz(const Eigen::Vector3d& p);

}  // namespace armlab::host::task
