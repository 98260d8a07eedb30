// The workspace twin's objects: the blocks and distractor shapes that lie on the board
// (armlab/common/workspace.hpp), the paints the twin's camera sees them in, and scenes of
// them: seeded random ones and scene files.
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

// Block geometry on the board: an upright pose (body z up) at a point with a yaw about
// world z [m, rad]; the yaw of such a rotation; whether two blocks' footprints overlap, with
// `shrink` [m] taken off each side first so that touching is not overlapping.
[[nodiscard]] Eigen::Isometry3d upright_pose(double x, double y, double z, double yaw);
[[nodiscard]] double yaw_of(const Eigen::Matrix3d& rotation);
[[nodiscard]] bool footprints_overlap(const Block& a, const Block& b, double shrink);

// The most objects (cubes + distractors) a random scene may ask for, and its highest
// pre-stack. 64 is under half of what the generator's rules fit in the region: over 60 seeds
// it placed at least 133 objects of the default sizes (at least 137 of 38 mm cubes alone)
// before it found no room, and 64 of 38 mm cubes, or 48 cubes and 16 distractors, placed
// for each of 200 seeds. So a request within the limit does not fail for want of room with
// the course's blocks, and one above it is refused before anything is placed.
inline constexpr int kMaxSceneObjects = 64;
inline constexpr int kMaxSceneStack = 10;
inline constexpr double kMinBlockSize = 0.01, kMaxBlockSize = 0.1;  // [m] as scene files allow

// Seeded random scenes. Blocks are cubes of the listed sizes and colours inside the region,
// yaw uniform, never overlapping one another, the tags or the arm's base plate; touching
// neighbours happen (a share are placed against an earlier block). Pre-stacks put a block
// on top of an earlier one of the same or larger size, up to max_stack high. A spec outside
// the limits above (or with shares outside 0..1) is refused, naming the value and the limit.
// One object a scene is to hold, by its kind (SceneSpec::objects).
struct SceneObject {
  Shape shape = Shape::kCube;
  Colour colour = Colour::kRed;
  double size = kSmallBlock;  // [m] kMinBlockSize..kMaxBlockSize
};
struct SceneSpec {
  int blocks = 8;  // blocks + distractors <= kMaxSceneObjects
  std::vector<double> sizes{kSmallBlock, kLargeBlock};
  std::vector<Colour> colours{kColours.begin(), kColours.end()};
  double x_min = -0.35, x_max = 0.35, y_min = 0.08, y_max = 0.40;  // [m] the region
  int max_stack = 1;         // 1 = no stacks .. kMaxSceneStack
  double stack_share = 0.3;  // of blocks placed on another when max_stack > 1
  double touch_share = 0.2;  // of board blocks placed against another
  int distractors = 0;       // extra non-cube shapes
  // When not empty: exactly these objects, placed in this order (ids 1, 2, ...), instead of
  // `blocks` cubes and `distractors` shapes drawn from `sizes` and `colours`. Only cubes
  // are pre-stacked, and only onto cubes.
  std::vector<SceneObject> objects;
  // With `confine`, every centre (a block placed against another or on a stack too) stays
  // inside the region and at a horizontal distance from the origin (the arm's base) within
  // r_min..r_max [m]; without it (the default) only the centres drawn at random do, and the
  // ring is not applied.
  bool confine = false;
  double r_min = 0, r_max = 1e9;  // [m]
};
[[nodiscard]] std::vector<Block> generate_scene(const Board& board, const SceneSpec& spec,
                                                std::uint64_t seed);

// Scene files (YAML): blocks: [{id, shape, colour, size, x, y, z, yaw}] in metres and
// radians, z the bottom of the block (default 0: the board; a block above another falls
// onto it when loaded). Throws ConfigError naming the field.
[[nodiscard]] std::vector<Block> parse_scene(const std::string& yaml_text,
                                             const std::string& source_name);
[[nodiscard]] std::vector<Block> load_scene(const std::string& path);
[[nodiscard]] std::string scene_to_yaml(const std::vector<Block>& blocks);

}  // namespace armlab::hil
