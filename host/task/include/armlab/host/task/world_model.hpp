// What the task layer believes is on the board: the blocks seen in camera frames, tracked
// from frame to frame by colour, size and position, with the stacks they form and the free
// places between them.
//
// Tracking: each detection is matched to the tracked block of its colour and size class
// whose top-face centre is nearest, within match_distance in 3-D; a detection that matches
// none starts a new block with a new id. A tracked block that a frame does not show is
// missed; after forget_after such frames (one, by default) it is dropped (a block picked
// up, knocked off the board, or hidden under another). Ids are never reused, so a plan can name a
// block across frames. Distractors (shapes that are not cubes) are tracked like blocks, flagged,
// with their shape, and matched to blocks of the same shape only.
//
// Geometry: a block's footprint is taken as the disc of its half diagonal around its top
// centre (yaw unknown to a caller that asks about a place), which errs on the safe side.
// Units: metres and radians, world frame.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "armlab/common/workspace.hpp"
#include "armlab/host/vision/detection.hpp"

namespace armlab::host::task {

struct TrackedBlock {
  int id = 0;
  workspace::Colour colour = workspace::Colour::kRed;
  workspace::BlockSize size = workspace::BlockSize::kSmall;
  bool distractor = false;                               // not a cube
  workspace::Shape shape = workspace::Shape::kCube;      // as the detector told it
  Eigen::Vector3d top_centre = Eigen::Vector3d::Zero();  // [m] world
  double yaw = 0;       // [rad] [-pi/4, pi/4) for cubes; other shapes: their body x (detection.hpp)
  int level = 0;        // 0 on the board
  double edge = 0.025;  // [m] the size class's edge; other shapes: their size (long and tall)
  int seen = 0;         // frames that showed it
  int missed = 0;       // frames in a row that did not

  [[nodiscard]] Eigen::Vector2d xy() const { return top_centre.head<2>(); }
  // A semicircle or an arch: flat top and bottom, so others stack on it (stack 'em high).
  [[nodiscard]] bool stackable_shape() const {
    return shape == workspace::Shape::kSemicircle || shape == workspace::Shape::kArch;
  }
  [[nodiscard]] double bottom() const { return top_centre.z() - edge; }
  // [m] half the diagonal of its top face: the radius of the disc its footprint stays in.
  [[nodiscard]] double radius() const { return edge * 0.7072; }
};

struct WorldModelOptions {
  double match_distance = 0.025;  // [m] a detection this near a tracked block is that block
  // Frames in a row without it before it is dropped: at once, by default. A block that is
  // not seen may have been knocked, covered by a place or picked; planning on where it was
  // costs a miss at best. One that was only hidden for a frame is found again (a new id).
  int forget_after = 1;
};

class WorldModel {
 public:
  explicit WorldModel(workspace::Board board, WorldModelOptions options = {});

  // Folds one frame's detections in (see the file's comment).
  void update(const std::vector<vision::DetectedBlock>& detections);
  // Drops a block at once (the gripper holds it).
  void forget(int id);

  [[nodiscard]] const std::vector<TrackedBlock>& blocks() const noexcept { return blocks_; }
  [[nodiscard]] const TrackedBlock* find(int id) const;
  [[nodiscard]] const workspace::Board& board() const noexcept { return board_; }
  [[nodiscard]] int frames() const noexcept { return frames_; }

  // [m] the highest top of the blocks whose footprint comes within `radius` of `xy` (0, the
  // board, when none does); `ignore` is left out.
  [[nodiscard]] double top_near(const Eigen::Vector2d& xy, double radius, int ignore = -1) const;
  // Whether a block of half diagonal `radius` at `xy` with `clearance` around it touches no
  // tracked block (but `ignore`), stays on the board and off the base plate and the tags.
  [[nodiscard]] bool is_free(const Eigen::Vector2d& xy, double radius, double clearance,
                             int ignore = -1) const;
  // As is_free for a square of half edge `half` at `yaw` (a block placed turned so), tighter
  // among blocks: it and each tracked block, a square at its yaw, have projections onto the
  // line between their centres at least `clearance` apart (a sufficient test of their being
  // that far apart). The board, the base plate and the tags as is_free.
  [[nodiscard]] bool is_free_square(const Eigen::Vector2d& xy, double half, double yaw,
                                    double clearance, int ignore = -1) const;
  // Whether another tracked block rests on `b`: its bottom at or above b's top (within
  // 10 mm) and its centre over b's top face (within b's half diagonal).
  [[nodiscard]] bool covered(const TrackedBlock& b) const;
  // The nearest neighbour's distance [m] from `xy` to the edge of its footprint disc, among
  // the blocks at or above height `z_min` [m] (infinity when there are none); `ignore` out.
  [[nodiscard]] double clearance_at(const Eigen::Vector2d& xy, int ignore = -1,
                                    double z_min = 0) const;

 private:
  workspace::Board board_;
  WorldModelOptions options_;
  std::vector<TrackedBlock> blocks_;
  int next_id_ = 1;
  int frames_ = 0;
};

}  // namespace armlab::host::task
