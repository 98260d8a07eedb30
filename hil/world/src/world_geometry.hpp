// The twin's objects seen from above, for the world's support and stability rules
// (world.hpp): every shape is a vertical prism (cube: a square, cylinder: a disk,
// semicircle: a half disk, arch: its rectangular outline, the tunnel not being a hole from
// above), so a block standing upright is its footprint polygon between its bottom and top.
// Polygons are convex, counter-clockwise, in the world's x-y plane [m], of fixed capacity
// (no allocation: the world runs in the emulator's physics step).
#pragma once

#include <Eigen/Geometry>
#include <array>

#include "armlab/hil/scene.hpp"

namespace armlab::hil::geom {

inline constexpr int kCircleVertices = 24;  // a disk's polygon (inscribed: 0.9 % short)
inline constexpr int kMaxVertices = 64;

struct Polygon {
  std::array<Eigen::Vector2d, kMaxVertices> v;
  int n = 0;
  void push(const Eigen::Vector2d& p) noexcept {
    if (n < kMaxVertices) v[static_cast<std::size_t>(n++)] = p;
  }
};

// The footprint of a block standing upright at its pose (world x-y).
[[nodiscard]] Polygon footprint(const Block& b) noexcept;
// The same in the body frame (body x-y), whatever the pose.
[[nodiscard]] Polygon footprint_local(const Block& b) noexcept;
// The circle round the footprint: centre the pose's x-y, this radius [m].
[[nodiscard]] double footprint_radius(const Block& b) noexcept;

// Convex a intersected with convex b (Sutherland-Hodgman); empty (n = 0) when disjoint.
[[nodiscard]] Polygon clip(const Polygon& a, const Polygon& b) noexcept;
[[nodiscard]] double area(const Polygon& p) noexcept;  // [m^2]
// The convex hull of the points (monotone chain).
[[nodiscard]] Polygon hull(Polygon points) noexcept;
// How far p lies outside the convex polygon [m]: the largest distance beyond an edge's line,
// negative inside (minus the distance to the nearest edge); `normal` that edge's outward
// normal. An empty polygon gives +infinity.
[[nodiscard]] double outside(const Polygon& poly, const Eigen::Vector2d& p,
                             Eigen::Vector2d* normal = nullptr) noexcept;

// Mass in units of a uniform density (the volume [m^3]) and the centre of mass in the
// body frame (the semicircle's lies toward its curve, the arch's above its box centre).
[[nodiscard]] double mass_of(const Block& b) noexcept;
[[nodiscard]] Eigen::Vector3d com_local(const Block& b) noexcept;
[[nodiscard]] inline Eigen::Vector3d com_of(const Block& b) noexcept {
  return b.pose * com_local(b);
}

// Stands a block upright where it is: a cube's body axis nearest vertical becomes z (a cube
// looks the same either way), other shapes keep their own z; the yaw follows.
void make_upright(Block& b) noexcept;

// Top and bottom heights of an upright block [m].
[[nodiscard]] inline double top_of(const Block& b) noexcept {
  return b.pose.translation().z() + b.half_extents().z();
}
[[nodiscard]] inline double bottom_of(const Block& b) noexcept {
  return b.pose.translation().z() - b.half_extents().z();
}

}  // namespace armlab::hil::geom
