// The workspace as every program sees it: the board (config/board.yaml) with its grid, base
// plate and AprilTags, and the vocabulary of the objects on it (colours, shapes, the two
// cube sizes). The twin (hil) places and renders objects on it; the host's vision finds
// them on it. What the paints look like to a camera is not part of the description: the
// twin's renderer has its paints, the detector learns its colour model (config/vision.yaml).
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

namespace armlab::workspace {

struct BoardTag {
  int id = 0;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // [m] world x, y
  double yaw = 0;  // [rad] the tag's +x (its top edge's direction) from world +x
};

struct Board {
  double x_min = -0.5, x_max = 0.5;      // [m]
  double y_min = -0.175, y_max = 0.475;  // [m]
  double grid = 0.05;                    // [m]
  double grid_line_width = 0.002;        // [m]
  // The mat and its grid lines as a camera sees them under ~5000 K light (8-bit BGR): the
  // detector's white reference, the renderer's paint.
  std::array<std::uint8_t, 3> surface_bgr{70, 72, 74};
  std::array<std::uint8_t, 3> grid_bgr{150, 150, 150};
  double base_x_min = -0.06, base_x_max = 0.06, base_y_min = -0.06, base_y_max = 0.06;  // [m]
  std::string tag_family = "tagStandard41h12";
  double tag_size = 0.04;  // [m] edge of the square libapriltag reports the corners of
  std::vector<BoardTag> tags;

  [[nodiscard]] bool on_board(double x, double y) const noexcept {
    return x >= x_min && x <= x_max && y >= y_min && y <= y_max;
  }
  [[nodiscard]] bool on_base_plate(double x, double y) const noexcept {
    return x >= base_x_min && x <= base_x_max && y >= base_y_min && y <= base_y_max;
  }
};

// Throws ConfigError naming the field and the value.
[[nodiscard]] Board load_board(const std::filesystem::path& path);
[[nodiscard]] Board parse_board(const std::string& yaml_text, const std::string& source_name);
[[nodiscard]] std::filesystem::path default_board_path();  // config/board.yaml of the source tree

// World corners of one board tag in libapriltag's order: p[0..3] = the tag's (-h, -h),
// (h, -h), (h, h), (-h, h) in its own frame (x along its yaw, y 90 deg left of it),
// h = tag_size / 2, on the board plane z = 0.
[[nodiscard]] std::array<Eigen::Vector3d, 4> tag_corners(const Board& board, const BoardTag& tag);

// The block colours, in rainbow order (ROYGBV).
enum class Colour : std::uint8_t { kRed, kOrange, kYellow, kGreen, kBlue, kViolet };
inline constexpr std::array<Colour, 6> kColours{Colour::kRed,   Colour::kOrange, Colour::kYellow,
                                                Colour::kGreen, Colour::kBlue,   Colour::kViolet};
[[nodiscard]] std::string_view to_string(Colour c) noexcept;
[[nodiscard]] std::optional<Colour> colour_from_string(std::string_view s) noexcept;

// Cubes are the blocks; the other shapes are distractors for the contests.
//   kCube:       size x size x size
//   kCylinder:   diameter size, height size, axis vertical (body z)
//   kSemicircle: half of a cylinder of diameter size cut along its axis, lying on the flat
//                face: size (body x) by size / 2 (body y) by size high, the curve toward +y
//   kArch:       a size x size/2 x size block (x, y, z) with a half-round tunnel of
//                diameter size/2 through it along body y, open at the bottom
enum class Shape : std::uint8_t { kCube, kCylinder, kSemicircle, kArch };
[[nodiscard]] std::string_view to_string(Shape s) noexcept;
[[nodiscard]] std::optional<Shape> shape_from_string(std::string_view s) noexcept;

// The two cube classes.
inline constexpr double kSmallBlock = 0.025;  // [m] cube edge
inline constexpr double kLargeBlock = 0.038;  // [m]
enum class BlockSize : std::uint8_t { kSmall, kLarge };
[[nodiscard]] constexpr double edge_of(BlockSize s) noexcept {
  return s == BlockSize::kLarge ? kLargeBlock : kSmallBlock;
}
[[nodiscard]] std::string_view to_string(BlockSize s) noexcept;

// Half extents [m] of a shape's bounding box in its body frame (origin at the box's centre,
// z up through the top face when resting).
[[nodiscard]] Eigen::Vector3d half_extents(Shape shape, double size) noexcept;

}  // namespace armlab::workspace
