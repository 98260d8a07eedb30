// To the sky's tower: where it stands and how high the cell's places reach there.
#pragma once
#include "armlab/common/arm_config.hpp"
#include "armlab/host/task/cell.hpp"
#include "armlab/host/task/contest_plan.hpp"
#include "armlab/host/task/reach.hpp"

namespace armlab::host::task {

// To the sky's places onto the tower: a short descent and a grasp tilted at most to
// near level, so that the tower's last places, far above the shoulder, stay in reach.
inline constexpr double kTowerApproach = 0.02;  // [m]
inline constexpr double kMinTowerPitch = 0.1;   // [rad] below horizontal
// [m] a tilted place's retreat toward the base: the fingers' front (the pads' half width
// ahead of the tool point, at most 12 mm) past the cube's near face (12.5 mm), 5 mm spare.
inline constexpr double kTowerBackOut = 0.035;

// The tower where the arm places highest straight down (its lower part goes on straight
// down), as high as the cell's places reach there (reach.hpp), tilted and then from the
// side: the planner's approach, clearance and grasp depth, tilted to near level. Sets the
// cell's approach and tilt, the plan's tower site, its cube count (`blocks`, at most the
// bound; 0: the bound) and each place's pitch (the analysis's, clear of the tower), and
// returns the bound.
StackBound plan_tower(const ArmConfig& config, int blocks, CellOptions& cell, PlanOptions& plan);

}  // namespace armlab::host::task
