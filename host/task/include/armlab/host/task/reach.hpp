// How high a stack the arm can build ("to the sky"): the tallest stack of cubes of one size
// on whose top the arm can still place another, from its kinematics and joint limits.
//
// A place is a vertical descent of the tool point onto the stack's top at a fixed grasp
// pitch (straight down, tilted, or from the side: pitch 0, the fingers level), ending with
// the held cube's bottom `clearance` over the top; the descent starts `approach` above, and
// a tilted place retreats `back_out` level toward the base (when set). Both
// ends need an inverse-kinematics solution inside the joint limits in which no link, the
// gripper nor a finger (kin::arm_solids) runs into the stack below: a place beside the base
// at a steep tilt reaches high, but the upper arm and forearm lean through the tower there.
// The search runs over the stack's horizontal distance from the base and over the pitch, and
// keeps the best.
#pragma once

#include "armlab/common/arm_config.hpp"

namespace armlab::host::task {

struct StackBound {
  double size = 0;      // [m] cube edge
  int blocks = 0;       // cubes in the tallest stack that can still be topped with one more,
                        // plus that one: the stack the arm can build
  double top = 0;       // [m] the built stack's top (blocks * size)
  double distance = 0;  // [m] from the base where that last place works
  double pitch = 0;     // [rad] the grasp pitch it takes (pi/2 straight down)
};

struct ReachOptions {
  double approach = 0.02;    // [m] the descent's length
  double back_out = 0;       // [m] a tilted place's retreat, level toward the base (0: straight up)
  double clearance = 0.003;  // [m] the cube's bottom over the top when released
  double grasp_depth = 0.5;  // the tool point this share of the edge below the cube's top
  double min_pitch = 0;      // [rad] the most tilted grasp considered (0: from the side)
  double link_margin = 0.001;  // [m] a link may graze the stack by this much (its boxes are
                               // drawn around the real parts)
  // [m] where a stack may stand: clear of the base plate (0.06 m square half width) by a
  // 25 mm cube's half diagonal and 5 mm, out to the arm's reach.
  double min_distance = 0.083, max_distance = 0.40;
};

[[nodiscard]] StackBound highest_stack(const ArmConfig& config, double size,
                                       const ReachOptions& options = {});

// Whether a place on a top at height `top` [m], `distance` [m] from the base, works at some
// pitch in [options.min_pitch, pi/2]; the straightest such pitch in `pitch`.
[[nodiscard]] bool can_place_on(const ArmConfig& config, double size, double top, double distance,
                                const ReachOptions& options, double& pitch);

}  // namespace armlab::host::task
