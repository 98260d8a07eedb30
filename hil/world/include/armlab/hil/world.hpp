// The workspace twin's physics: blocks on the board, the arm knocking them, the gripper's
// fingers closing on them, carrying, releasing, stacking and toppling. The arm's pose comes
// from FK of the emulated joints; the world attaches to the ServoBus as its JointContact, so
// a gripper closing on a block stalls at the block's width (its Present Position and Current
// show it). Blocks at rest always stand upright (body z up); only the held block and what
// rides on it tilt with the tool.
//
// Grasp and release, in the tool frame (x along the fingers toward their tips, y the closing
// direction, z across the pads; see ik.hpp), with the tool point between the fingertips:
// - Grasp: a block is taken when the pads close on it with its centre within the pads'
//   width (|z| <= pad_width / 2 of the face centre), the pads reaching at least
//   kMinGraspDepth down its sides, and its yaw within kMaxGraspYaw of the pads' faces
//   (modulo a quarter turn). The closing pads push it to the middle and square it up; the
//   fingers stop at its width. Closing on nothing closes fully.
// - Release: opening the pads wider than the held block lets it go upright where it is; it
//   then falls and settles like any block (below).
//
// Support and stability (every shape is a vertical prism; see world_geometry.hpp):
// - A block rests on the highest top under its real footprint (a cylinder's disk, a
//   semicircle's half disk, a cube's or an arch's rectangle; arches have flat tops), or on
//   the board. It touches every block whose top is within kLevel of its bottom; its support
//   region is the convex hull of those contact patches (so a block bridging two neighbours
//   stands), and its `support` the one whose footprint holds its centre of mass best.
// - For every block, the combined centre of mass of it and everything resting on it,
//   directly or higher up, must lie inside its support region with kSupportMargin to spare;
//   otherwise that block topples with its load, the lowest failing support first (so a
//   leaning tower whose blocks each sit over the one below falls when the whole above a
//   block does not). Masses are volumes at one density.
// - Toppling: the block goes over the edge its centre of mass crossed and lands where its
//   footprint, moved on in that direction, first finds a surface it is stable on that is
//   not above the level it fell from (a block standing higher in the way stops it: it stays
//   where it is, leaning on that neighbour, never inside it). A cube turns a quarter about the
//   edge; other shapes keep their yaw. What rested on it then falls straight down onto whatever is
//   under it and is judged the same way. A block whose support is taken away falls straight
//   down with its load. Blocks that end off the board are counted and lie beside it (below
//   z = 0).
//
// Knocks: every link of the arm (the boxes of kin::arm_solids at the present joint angles,
// the fingers as FingerGeometry has them) and the held block with what rides on it push a
// block they overlap out of their way, horizontally, by the shortest such move, together
// with its load; a block so pushed into a neighbour pushes it on in turn. The held block
// pressing down onto a block (the vertical overlap the smaller) is a placing, not a knock.
// A pushed block off its support falls, and blocks on it fall with it. Each touch counts once
// however long it lasts.
//
// Riders (blocks resting on the held block when it is taken, and on those): they are carried
// with it, fixed to it by friction, as long as the centre of mass of each rider and its
// load, seen along gravity, lies over its support's top face with kSupportMargin to spare
// and that face tilts less than kMaxRideTilt (the friction angle of wood on wood).
// Otherwise the rider and what is on it come off: upright where they are, they fall and
// settle as above (each counted as a topple). On release the riders go down with the block.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/kinematics.hpp"
#include "armlab/hil/bus.hpp"
#include "armlab/hil/scene.hpp"

namespace armlab::hil {

namespace geom {
struct Polygon;  // world_geometry.hpp
}

struct WorldEvents {
  std::uint64_t grasps = 0;     // blocks taken by the fingers
  std::uint64_t releases = 0;   // held blocks let go
  std::uint64_t misses = 0;     // closings that took nothing
  std::uint64_t knocks = 0;     // blocks pushed by the gripper
  std::uint64_t topples = 0;    // blocks that fell over an edge
  std::uint64_t off_board = 0;  // blocks that ended off the board
};

struct BlockTruth {
  Block block;
  int level = 0;  // 0 on the board, 1 on one block, ...; -1 held, riding or off the board
  bool held = false;
  bool riding = false;  // resting on the held block (or on a rider), carried with it
  bool off_board = false;
  int support = -1;  // id of the block it rests on, -1 for the board
};

// Finger geometry (metres) beyond the arm description's gripper section.
struct FingerGeometry {
  double length = 0.030;     // along tool x, back from the tips
  double pad_width = 0.020;  // along tool z
  double thickness = 0.006;  // behind the pad, along tool y
};

class World : public JointContact {
 public:
  static constexpr double kMinGraspDepth = 0.005;  // [m]
  static constexpr double kMaxGraspYaw = 0.26;     // [rad] about 15 degrees
  static constexpr double kSupportMargin = 0.001;  // [m]
  static constexpr double kLevel = 0.001;          // [m] a top this near a bottom touches it
  static constexpr double kMaxRideTilt = 0.30;     // [rad] about 17 degrees

  World(const ArmConfig& config, Board board, FingerGeometry fingers = {});

  // Replaces the blocks. Each falls from its pose onto what lies below it (so z may be left
  // at the bottom of a stack and refined); throws armlab::Error naming the block when ids
  // repeat, a block is off the board, sizes are out of 0.01..0.1 m, or two blocks overlap.
  void load(std::vector<Block> blocks);
  [[nodiscard]] std::vector<BlockTruth> truth() const;
  [[nodiscard]] const std::vector<Block>& blocks() const noexcept { return blocks_; }
  [[nodiscard]] const WorldEvents& events() const noexcept { return events_; }
  [[nodiscard]] std::optional<int> held() const noexcept;
  [[nodiscard]] const Board& board() const noexcept { return board_; }

  // The tool pose and each finger's distance from the centre at the last step.
  [[nodiscard]] const Eigen::Isometry3d& tool() const noexcept { return tool_; }
  [[nodiscard]] double finger_offset() const noexcept { return finger_; }
  [[nodiscard]] const kin::JointAngles& arm_joints() const noexcept { return q_; }
  [[nodiscard]] double gripper_angle() const noexcept { return gripper_angle_; }  // [rad]
  [[nodiscard]] const kin::ArmKinematics& kinematics() const noexcept { return fk_; }
  [[nodiscard]] const ArmConfig& config() const noexcept { return config_; }

  // JointContact
  void travel(std::size_t joint, double& lower, double& upper) const override;
  void after_step(const std::vector<JointState>& joints, double time) override;

  // The same, from angles directly (tests, tools): arm joints and the gripper joint.
  void step(const kin::JointAngles& q, double gripper_angle);

 private:
  struct Box {  // an oriented box: world_from_box and half extents
    Eigen::Isometry3d pose;
    Eigen::Vector3d half;
  };
  [[nodiscard]] Box finger_box(int side) const;  // side -1 or +1 along tool y
  [[nodiscard]] static Box box_of(const Block& b);
  [[nodiscard]] static bool overlap(const Box& a, const Box& b);
  [[nodiscard]] int index_of(int id) const;
  void load_checked(std::vector<Block> blocks);
  // A block between the pads the grasp rules accept, or -1; `width` its half width.
  [[nodiscard]] int graspable(double& half_width) const;
  void grasp(std::size_t i);
  void release();

  // Support and stability (world_settle.cpp).
  [[nodiscard]] bool resting(std::size_t j) const noexcept;  // on the board or a block
  // The height block i comes to rest at falling straight down: the highest top of a resting
  // block under its footprint and below its centre, or the board.
  [[nodiscard]] double landing_height(std::size_t i) const;
  // The convex hull of block i's contact patches with the blocks its bottom touches, and the
  // index of the one holding its centre of mass best (-1: none); empty on the board.
  [[nodiscard]] geom::Polygon support_region(std::size_t i, int& primary) const;
  [[nodiscard]] bool rests_on(std::size_t k, std::size_t i) const;  // directly or higher up
  // The centre of mass of block i and everything resting on it, and their mass.
  [[nodiscard]] Eigen::Vector3d load_com(std::size_t i, double& mass) const;
  void refresh_supports();
  // Brings every resting block to rest: falls, then topples, until nothing moves.
  void settle_all();
  [[nodiscard]] bool settle_pass();
  void fall(std::size_t i);
  // Topples block i over the edge in direction `dir` (world x-y); false when it cannot move.
  [[nodiscard]] bool topple(std::size_t i, const Eigen::Vector2d& dir);
  [[nodiscard]] bool stable_alone(std::size_t i) const;
  // Where a toppling block i stands now (world_topple.cpp): the surface under it not above
  // `from`, whether a block standing higher is in the way, or whether it still touches one
  // of the blocks it goes over (left_); its load (mask_) neither.
  enum class Spot : std::uint8_t { kFree, kBlocked, kStillOn };
  [[nodiscard]] Spot spot_for(std::size_t i, double from, double& surface) const;
  // Whether block i's load (mask_) moved by `shift` meets no other block.
  [[nodiscard]] bool load_clear(std::size_t i, const Eigen::Vector3d& shift) const;
  void check_off_board(std::size_t i);

  // Knocks (world_contact.cpp).
  // `candidate`: the block being grasped (its pads are not knocks), -1 none.
  void knock_check(int candidate);
  // Pushes block i (and its load) out of `pusher`, then what it was pushed into.
  // Along `along` (world, horizontal) when given, else the shortest way out.
  void push_out(std::size_t i, const Box& pusher, int depth,
                const Eigen::Vector3d* along = nullptr);
  // Moves block i and its load by `by`, then pushes on what it was moved into.
  void shove(std::size_t i, const Eigen::Vector3d& by, int depth);
  void move_with_load(std::size_t i, const Eigen::Vector3d& by);
  // The least t >= 0 by which box b moved along u is clear of box a.
  [[nodiscard]] static double clear_along(const Box& a, const Box& b, const Eigen::Vector3d& u);
  // Whether a part of the arm or a carried block overlaps block i (touch: within 0.5 mm;
  // hit: by more, and not a placing), and which box hit it.
  void contact(std::size_t i, const Box* parts, std::size_t count, bool& touch, int& hit,
               Box& pusher) const;
  // The horizontal move of box b out of box a the shortest among the boxes' own horizontal
  // directions and the line between their centres.
  [[nodiscard]] static Eigen::Vector3d shortest_push(const Box& a, const Box& b);

  // Riders (world_ride.cpp).
  void pick_up_riders(const Eigen::Isometry3d& held_before);
  void carry_riders();
  void drop_rider(std::size_t k, bool count);  // k and what rides on it come off
  [[nodiscard]] bool ride_holds(std::size_t k) const;

  ArmConfig config_;
  Board board_;
  FingerGeometry fingers_;
  kin::ArmKinematics fk_;
  int gripper_joint_ = -1;
  std::vector<Block> blocks_;
  std::vector<int> support_;  // per block: id it rests on, -1 board
  std::vector<int> under_;    // per block: index of that block, -1 board
  std::vector<bool> off_board_;
  std::vector<bool> touching_;  // per block: a part of the arm touched it at the last step
  std::vector<bool> riding_;    // per block: carried on the held block
  std::vector<Eigen::Isometry3d> held_from_;  // per rider: its pose in the held block's frame
  std::vector<std::size_t> order_;            // scratch: resting blocks, lowest first
  std::vector<bool> mask_;                    // scratch: a block's load
  std::vector<bool> left_;                    // scratch: what a toppling block leaves
  std::vector<bool> placed_;  // while loading: blocks already settled (the rest are not there)
  int riders_ = 0;
  bool counting_ = true;  // count topples (not while loading a scene)
  int held_ = -1;         // index into blocks_
  Eigen::Isometry3d tool_from_held_ = Eigen::Isometry3d::Identity();
  double held_half_width_ = 0;
  double stop_angle_ = -1e9;  // gripper joint lower travel while closing on a block
  bool closing_ = false;
  bool miss_counted_ = false;
  Eigen::Isometry3d tool_ = Eigen::Isometry3d::Identity();
  kin::JointAngles q_{};
  double gripper_angle_ = 0;  // [rad] the gripper joint at the last step
  double finger_ = 0;
  double last_finger_ = 0;
  WorldEvents events_;
};

}  // namespace armlab::hil
