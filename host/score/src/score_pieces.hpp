// The truth as the scoring reads it: each object (cube or shape) with its pose and support,
// the stacks they form, and the straight lines a set of centres makes. Private to
// host/score/src/score*.cpp.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "armlab/common/contest_geometry.hpp"
#include "armlab/common/workspace.hpp"

namespace armlab::hil::v1 {
class WorldState;
}  // namespace armlab::hil::v1

namespace armlab::host::task::scoring {

struct Piece {
  int id = 0;
  workspace::Shape shape = workspace::Shape::kCube;
  workspace::Colour colour = workspace::Colour::kRed;
  double size = 0;                                         // [m]
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();        // [m] world
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // world_from_body
  double yaw = 0;                                          // [rad]
  int level = 0;  // 0 on the board, 1 on one block, ...; -1 held or off the board
  bool held = false, off_board = false;
  int support = -1;  // id of the piece under it, -1 the board

  [[nodiscard]] bool cube() const noexcept { return shape == workspace::Shape::kCube; }
  [[nodiscard]] bool resting() const noexcept { return !held && !off_board && level >= 0; }
  [[nodiscard]] workspace::BlockSize size_class() const noexcept {
    return contest::size_class(size);
  }
  [[nodiscard]] bool upright(double tolerance) const noexcept;
  // Whether a vertical line through (x, y) passes through the piece at its centre's height.
  [[nodiscard]] bool covers(const Eigen::Vector2d& xy) const noexcept;
};

// The truth's objects; one it cannot read (unknown shape or colour) is left out with a note.
[[nodiscard]] std::vector<Piece> pieces_of(const armlab::hil::v1::WorldState& truth,
                                           std::vector<std::string>& notes);

// A stack: a piece resting on the board and every resting piece above it (through the
// supports), from the bottom up by level; height = its highest level + 1.
struct Stack {
  std::vector<const Piece*> pieces;  // [0] the bottom
  int height = 1;
  [[nodiscard]] const Piece& bottom() const { return *pieces.front(); }
  // One piece per level, each on the one below.
  [[nodiscard]] bool column() const;
};
[[nodiscard]] std::vector<Stack> stacks_of(const std::vector<Piece>& pieces);

// A straight line of centres (line 'em up): its members (indices into the candidates) from
// one end to the other, the fitted line, and each member's distance from it.
struct Line {
  std::vector<std::size_t> members;  // sorted along `direction`
  Eigen::Vector2d point = Eigen::Vector2d::Zero(), direction = Eigen::Vector2d::UnitX();
  double worst = 0;             // [m] the farthest centre from the line
  double length = 0;            // [m] outer edge to outer edge along the line
  double t_min = 0, t_max = 0;  // [m] the members' outer edges along the line from `point`
};
// The largest set of the candidates whose centres lie within `tolerance` of one straight
// line and whose length is under `max_length` (ties: the straighter); none for fewer than
// two candidates.
[[nodiscard]] std::optional<Line> find_line(const std::vector<const Piece*>& candidates,
                                            double tolerance, double max_length);

// Which of the colours (rainbow indices, in line order) are in rainbow order: the longest
// strictly increasing run read either way (the larger; forward on a tie).
[[nodiscard]] std::vector<bool> in_rainbow_order(const std::vector<int>& colours);

// "3, 5, 7": ids for a line's detail.
[[nodiscard]] std::string id_list(const std::vector<const Piece*>& pieces);
[[nodiscard]] std::string mm(double metres);  // "312 mm"

}  // namespace armlab::host::task::scoring
