#include "armlab/host/task/tower.hpp"

#include <algorithm>

#include "armlab/common/workspace.hpp"

namespace armlab::host::task {

StackBound plan_tower(const ArmConfig& config, int blocks, CellOptions& cell, PlanOptions& plan) {
  cell.motion.approach_height = kTowerApproach;
  cell.motion.max_pitch_change = kPi / 2 - kMinTowerPitch;
  ReachOptions places;
  places.approach = cell.motion.approach_height;
  places.clearance = cell.motion.release_clearance;
  places.grasp_depth = cell.motion.grasp_depth;
  places.min_pitch = kMinTowerPitch;
  places.back_out = kTowerBackOut;
  ReachOptions straight_down = places;
  straight_down.min_pitch = kPi / 2;
  const double site = highest_stack(config, workspace::kSmallBlock, straight_down).distance;
  ReachOptions there = places;
  there.min_distance = there.max_distance = site;
  const StackBound bound = highest_stack(config, workspace::kSmallBlock, there);
  plan.tower = Eigen::Vector2d(-site, 0.0);
  plan.blocks = blocks > 0 ? std::min(blocks, bound.blocks) : bound.blocks;
  // Each place at the pitch the analysis found clear of the tower under it.
  plan.tower_back_out = kTowerBackOut;
  plan.tower_pitches.clear();
  for (int n = 0; n < plan.blocks; ++n) {
    double pitch = kPi / 2;
    if (!can_place_on(config, workspace::kSmallBlock, n * workspace::kSmallBlock, site, there,
                      pitch))
      break;
    plan.tower_pitches.push_back(pitch);
  }
  return bound;
}

}  // namespace armlab::host::task
