// Shared by the world's unit tests: the arm description and board, cubes, an arm that drives
// the world along straight tool paths, and checks over the whole board.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "armlab/common/error.hpp"
#include "armlab/hil/world.hpp"
#include "armlab/host/motion/ik.hpp"
#include "armlab/host/motion/pick_place.hpp"

namespace armlab::hil {

inline const ArmConfig& config() {
  static const ArmConfig c = load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  return c;
}
inline const Board& board() {
  static const Board b = load_board(std::string(ARMLAB_SOURCE_DIR) + "/config/board.yaml");
  return b;
}

inline Block cube(int id, double x, double y, double z_bottom, double yaw = 0,
                  double size = kSmallBlock, Colour c = Colour::kRed) {
  Block b;
  b.id = id;
  b.colour = c;
  b.size = size;
  b.pose = Eigen::Isometry3d::Identity();
  b.pose.translation() = Eigen::Vector3d(x, y, z_bottom + size / 2);
  b.pose.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return b;
}

// Drives the world as the emulated joints would: the tool pointing down at a world point
// with the fingers' closing direction at `yaw`, and the gripper joint, which stalls where
// the world's travel says.
class Arm {
 public:
  explicit Arm(World& w) : world_(w), ik_(config()) {
    gripper_ = config().joint_index(config().gripper.joint);
    angle_ = config().joints[static_cast<std::size_t>(gripper_)].upper;
    // Pointing down over the middle of the board.
    host::IkTarget start =
        host::world_to_base_target(world_.kinematics(), {0, 0.25, 0.15}, kPi / 2, 0);
    start.fold_cube_symmetry = true;
    q_ = ik_.solve(start, kin::JointAngles{}).solutions.front().q;
    world_.step(q_, angle_);
  }
  // Moves the tool point in 1 mm steps along a straight line.
  void move_to(const Eigen::Vector3d& p, double yaw, double pitch = kPi / 2) {
    const Eigen::Vector3d from = world_.tool().translation();
    const int steps = std::max(1, static_cast<int>((p - from).norm() / 1e-3));
    for (int k = 1; k <= steps; ++k) {
      const Eigen::Vector3d x = from + (p - from) * (static_cast<double>(k) / steps);
      // The fingers are symmetric and so are cubes: any quarter turn of the roll will do.
      host::IkTarget t = host::world_to_base_target(world_.kinematics(), x, pitch, yaw);
      t.fold_cube_symmetry = true;
      q_ = ik_.solve(t, q_).solutions.front().q;
      world_.step(q_, angle_);
      if (on_step) on_step();
    }
  }
  std::function<void()> on_step;  // called after every step of the world
  void close() { drive(-1); }
  void open() { drive(+1); }
  [[nodiscard]] double inner() const {
    return config().finger_offset(angle_) - config().gripper.pad_thickness;
  }

 private:
  void drive(int direction) {
    const JointConfig& jc = config().joints[static_cast<std::size_t>(gripper_)];
    for (int k = 0; k < 400; ++k) {
      double lo = jc.lower, hi = jc.upper;
      world_.travel(static_cast<std::size_t>(gripper_), lo, hi);
      angle_ = std::clamp(angle_ + direction * 0.01, std::min(lo, angle_), hi);
      world_.step(q_, angle_);
    }
  }
  World& world_;
  host::InverseKinematics ik_;
  int gripper_ = 0;
  double angle_ = 0;
  kin::JointAngles q_{};
};

inline const BlockTruth& truth_of(const std::vector<BlockTruth>& t, int id) {
  for (const BlockTruth& b : t) {
    if (b.block.id == id) return b;
  }
  throw Error("no block " + std::to_string(id));
}

// Every block's id, pose and state, for failure messages.
inline std::string describe(const World& w) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  for (const BlockTruth& t : w.truth()) {
    const Eigen::Vector3d c = t.block.pose.translation() * 1e3;
    s << "\n  block " << t.block.id << " size " << t.block.size * 1e3 << " at (" << c.x() << ", "
      << c.y() << ", " << c.z() << ") mm level " << t.level << " on " << t.support
      << (t.held ? " held" : "") << (t.riding ? " riding" : "") << (t.off_board ? " off" : "");
  }
  return s.str();
}

// Whether two oriented boxes (world_from_box, half extents [m]) overlap: the separating
// axis test.
inline bool obb_overlap(const Eigen::Isometry3d& pa, const Eigen::Vector3d& ha,
                        const Eigen::Isometry3d& pb, const Eigen::Vector3d& hb) {
  const Eigen::Matrix3d ra = pa.linear(), rb = pb.linear();
  const Eigen::Vector3d d = pb.translation() - pa.translation();
  const auto separated = [&](const Eigen::Vector3d& n) {
    if (n.squaredNorm() < 1e-12) return false;
    double r = 0;
    for (int k = 0; k < 3; ++k)
      r += ha[k] * std::abs(n.dot(ra.col(k))) + hb[k] * std::abs(n.dot(rb.col(k)));
    return std::abs(d.dot(n)) > r;
  };
  for (int k = 0; k < 3; ++k) {
    if (separated(ra.col(k)) || separated(rb.col(k))) return false;
  }
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      if (separated(ra.col(i).cross(rb.col(k)))) return false;
    }
  }
  return true;
}

// Whether two blocks' boxes overlap by more than `shrink` [m] on every side.
inline bool boxes_overlap(const Block& a, const Block& b, double shrink = 5e-4) {
  return obb_overlap(a.pose, a.half_extents().array() - shrink, b.pose,
                     b.half_extents().array() - shrink);
}

// The first pair of blocks on the board (or held) whose boxes overlap, or "".
inline std::string first_overlap(const World& w) {
  const auto t = w.truth();
  for (std::size_t i = 0; i < t.size(); ++i) {
    for (std::size_t j = i + 1; j < t.size(); ++j) {
      if (t[i].off_board || t[j].off_board) continue;
      if (boxes_overlap(t[i].block, t[j].block))
        return "block " + std::to_string(t[i].block.id) + " overlaps block " +
               std::to_string(t[j].block.id) + describe(w);
    }
  }
  return "";
}

}  // namespace armlab::hil
