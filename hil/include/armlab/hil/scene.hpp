// The workspace twin's objects: the blocks and distractor shapes that lie on the board
// (armlab/common/workspace.hpp), and the paints the twin's camera sees them in.
//
// Units: metres and radians, world frame (origin at the arm's base, +x right, +y away from
// the arm over the board, +z up; the board's top surface is z = 0).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "armlab/common/workspace.hpp"

namespace armlab::hil {

// The workspace's description and vocabulary live in common (armlab/common/workspace.hpp);
// the twin uses them under their own names.
using workspace::Board;
using workspace::BoardTag;
using workspace::Colour;
using workspace::colour_from_string;
using workspace::default_board_path;
using workspace::kColours;
using workspace::kLargeBlock;
using workspace::kSmallBlock;
using workspace::load_board;
using workspace::parse_board;
using workspace::Shape;
using workspace::shape_from_string;
using workspace::to_string;

// The paint's colour under white light (8-bit BGR), what the renderer shades.
[[nodiscard]] std::array<std::uint8_t, 3> paint_bgr(Colour c) noexcept;

struct Block {
  int id = 0;
  Shape shape = Shape::kCube;
  Colour colour = Colour::kRed;
  double size = kSmallBlock;  // [m] see Shape
  // The body frame: origin at the centre of the bounding box, z up through the top face
  // when resting; world_from_body.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();

  // Half extents of the bounding box in the body frame [m].
  [[nodiscard]] Eigen::Vector3d half_extents() const noexcept;
  [[nodiscard]] double height() const noexcept { return 2 * half_extents().z(); }
};

}  // namespace armlab::hil
