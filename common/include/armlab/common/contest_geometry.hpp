// Where the contests happen on the board (docs/contests.md), shared by the twin's scene
// generator and the host's planning and scoring: the region the blocks start in, pick 'n
// stack's tool box, and the line between the two cube sizes.
//
// Units: metres, world frame (origin at the arm's base, +x right, +y away from the arm).
#pragma once

#include <Eigen/Core>

#include "armlab/common/workspace.hpp"

namespace armlab::contest {

// Where a contest's blocks start: every centre inside the rectangle and at a horizontal
// distance from the base within [r_min, r_max], so that the arm can pick each one straight
// down (and in the +y half, in front of the arm, as the sorting contests want).
struct StartRegion {
  double x_min = -0.30, x_max = 0.30;  // [m]
  double y_min = 0.10, y_max = 0.33;   // [m]
  double r_min = 0.12, r_max = 0.33;   // [m] from the origin, in the board plane
  [[nodiscard]] bool contains(double x, double y) const noexcept;
};
inline constexpr StartRegion kStartRegion{};

// Pick 'n stack: "the tool stays inside the box the tags bound and under 30 cm". The box is
// the axis-aligned rectangle around every board tag's printed square (9/5 of the tag size
// libapriltag reports, workspace.hpp), up to kToolBoxHeight above the board.
inline constexpr double kToolBoxHeight = 0.30;  // [m]
struct ToolBox {
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;  // [m]
  double z_max = kToolBoxHeight;                      // [m]
  [[nodiscard]] bool contains(const Eigen::Vector3d& p) const noexcept {
    return p.x() >= x_min && p.x() <= x_max && p.y() >= y_min && p.y() <= y_max && p.z() <= z_max;
  }
};
// Throws armlab::Error when the board has no tags.
[[nodiscard]] ToolBox tool_box(const workspace::Board& board);

// A cube is small below this edge (halfway between the 25 and 38 mm classes).
inline constexpr double kSizeSplit = (workspace::kSmallBlock + workspace::kLargeBlock) / 2;  // [m]
[[nodiscard]] constexpr workspace::BlockSize size_class(double edge) noexcept {
  return edge < kSizeSplit ? workspace::BlockSize::kSmall : workspace::BlockSize::kLarge;
}

}  // namespace armlab::contest
