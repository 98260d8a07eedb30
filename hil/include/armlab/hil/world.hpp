// The workspace twin's physics: blocks on the board, the gripper's fingers closing on them,
// carrying, releasing, stacking, toppling and knocking. The tool pose comes from FK of the
// emulated joints; the world attaches to the ServoBus as its JointContact, so a gripper
// closing on a block stalls at the block's width (its Present Position and Current show it).
//
// The rules, in the tool frame (x along the fingers toward their tips, y the closing
// direction, z across the pads; see ik.hpp), with the tool point between the fingertips:
// - Grasp: a block is taken when the pads close on it with its centre within the pads'
//   width (|z| <= pad_width / 2 of the face centre), the pads reaching at least
//   kMinGraspDepth down its sides, and its yaw within kMaxGraspYaw of the pads' faces
//   (modulo a quarter turn). The closing pads push it to the middle and square it up; the
//   fingers stop at its width. Closing on nothing closes fully.
// - Release: opening the pads wider than the held block drops it upright onto whatever lies
//   below (board or a block top); it stays if its centre of mass is over the support with
//   kSupportMargin to spare, otherwise it topples off the edge to the level below.
// - Knock: a finger that overlaps a block it is not holding pushes it out of the way
//   (horizontally, away from the finger); a block pushed off its support falls, and blocks
//   resting on a moved block fall with it. Each contact counts once; blocks that end off
//   the board are counted and lie beside it (below z = 0).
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
  int level = 0;  // 0 on the board, 1 on one block, ...; -1 held or off the board
  bool held = false;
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
  // Lets block i fall from where it is onto what lies below it; topples when unstable.
  void settle(std::size_t i, bool count_topple, int depth = 0);
  // Top height of what lies under block i's footprint (board 0 or a block), and which.
  [[nodiscard]] double support_under(std::size_t i, int& support) const;
  void knock_check();
  // Blocks resting on block i fall (after i moved).
  void drop_dependents(int id, int depth);

  ArmConfig config_;
  Board board_;
  FingerGeometry fingers_;
  kin::ArmKinematics fk_;
  int gripper_joint_ = -1;
  std::vector<Block> blocks_;
  std::vector<int> support_;  // per block: id it rests on, -1 board
  std::vector<bool> off_board_;
  std::vector<bool> touching_;  // per block: a finger overlapped it at the last step
  int held_ = -1;               // index into blocks_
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
