#include "armlab/hil/world.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <sstream>

#include "armlab/common/arm_solids.hpp"
#include "armlab/common/error.hpp"
#include "world_geometry.hpp"

namespace armlab::hil {

namespace {

std::string mm(double v) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  s << v * 1e3 << " mm";
  return s.str();
}

}  // namespace

World::World(const ArmConfig& config, Board board, FingerGeometry fingers)
    : config_(config), board_(std::move(board)), fingers_(fingers), fk_(config) {
  gripper_joint_ = config_.joint_index(config_.gripper.joint);
  finger_ = last_finger_ = config_.gripper.finger_max;
  // Open, as finger_max has it, until the first step.
  if (const JointConfig* g = config_.joint(config_.gripper.joint)) gripper_angle_ = g->upper;
  tool_ = fk_.fk_world(q_);
}

int World::index_of(int id) const {
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    if (blocks_[i].id == id) return static_cast<int>(i);
  }
  return -1;
}

std::optional<int> World::held() const noexcept {
  if (held_ < 0) return std::nullopt;
  return blocks_[static_cast<std::size_t>(held_)].id;
}

void World::load(std::vector<Block> blocks) {
  // All or nothing: a refused scene leaves the world as it was.
  const std::vector<Block> old_blocks = blocks_;
  const std::vector<int> old_support = support_, old_under = under_;
  const std::vector<bool> old_off = off_board_, old_touching = touching_, old_riding = riding_;
  const std::vector<Eigen::Isometry3d> old_held_from = held_from_;
  const int old_riders = riders_;
  const int old_held = held_;
  const WorldEvents old_events = events_;
  try {
    load_checked(std::move(blocks));
  } catch (...) {
    blocks_ = old_blocks;
    support_ = old_support;
    under_ = old_under;
    off_board_ = old_off;
    touching_ = old_touching;
    riding_ = old_riding;
    held_from_ = old_held_from;
    riders_ = old_riders;
    placed_.assign(blocks_.size(), true);
    mask_.assign(blocks_.size(), false);
    left_.assign(blocks_.size(), false);
    counting_ = true;
    held_ = old_held;
    events_ = old_events;
    throw;
  }
}

void World::load_checked(std::vector<Block> blocks) {
  std::set<int> ids;
  for (const Block& b : blocks) {
    const std::string name = "block " + std::to_string(b.id);
    if (!ids.insert(b.id).second) throw Error(name + ": the id appears twice");
    if (!(b.size >= 0.01 && b.size <= 0.1))
      throw Error(name + ": size " + mm(b.size) + " is outside 10..100 mm");
    const Eigen::Vector3d c = b.pose.translation();
    if (!board_.on_board(c.x(), c.y()))
      throw Error(name + ": centre (" + mm(c.x()) + ", " + mm(c.y()) + ") is off the board");
  }
  blocks_ = std::move(blocks);
  events_ = {};
  miss_counted_ = false;
  const std::size_t n = blocks_.size();
  support_.assign(n, -1);
  under_.assign(n, -1);
  off_board_.assign(n, false);
  touching_.assign(n, false);
  riding_.assign(n, false);
  held_from_.assign(n, Eigen::Isometry3d::Identity());
  mask_.assign(n, false);
  left_.assign(n, false);
  placed_.assign(n, false);
  order_.clear();
  order_.reserve(n);
  riders_ = 0;
  held_ = -1;
  stop_angle_ = -1e9;
  // Settle from the bottom up: each falls onto what is already settled under it.
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return blocks_[a].pose.translation().z() - blocks_[a].half_extents().z() <
           blocks_[b].pose.translation().z() - blocks_[b].half_extents().z();
  });
  for (const std::size_t i : order) {
    // Upright at the given yaw, falling from where it was given.
    Block& b = blocks_[i];
    const Eigen::Vector3d c = b.pose.translation();
    b.pose = upright_pose(c.x(), c.y(), c.z(), yaw_of(b.pose.linear()));
    for (std::size_t j = 0; j < n; ++j) {
      if (!placed_[j]) continue;
      const double top_j = blocks_[j].pose.translation().z() + blocks_[j].half_extents().z();
      const double bottom_i = c.z() - b.half_extents().z();
      if (footprints_overlap(b, blocks_[j], 5e-4) && bottom_i < top_j - 2e-3) {
        throw Error("block " + std::to_string(b.id) + " overlaps block " +
                    std::to_string(blocks_[j].id));
      }
    }
    b.pose.translation().z() = landing_height(i) + b.half_extents().z();
    placed_[i] = true;
  }
  // Then the stability rules, uncounted: a scene that cannot stand comes to rest first.
  counting_ = false;
  settle_all();
  counting_ = true;
  spdlog::debug("world: {} blocks loaded", n);
}

std::vector<BlockTruth> World::truth() const {
  std::vector<BlockTruth> out;
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    BlockTruth t;
    t.block = blocks_[i];
    t.held = static_cast<int>(i) == held_;
    t.off_board = off_board_[i];
    t.riding = riding_[i];
    t.support = support_[i];
    if (t.held || t.off_board || t.riding) {
      t.level = -1;
    } else {
      int level = 0, s = support_[i];
      while (s >= 0 && level < 100) {
        ++level;
        const int k = index_of(s);
        s = k < 0 ? -1 : support_[static_cast<std::size_t>(k)];
      }
      t.level = level;
    }
    out.push_back(t);
  }
  return out;
}

World::Box World::box_of(const Block& b) {
  return {b.pose, b.half_extents()};
}

World::Box World::finger_box(int side) const {
  const double inner = finger_ - config_.gripper.pad_thickness;
  const double outer = finger_ + fingers_.thickness;
  Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
  local.translation() = Eigen::Vector3d(-fingers_.length / 2, side * 0.5 * (inner + outer), 0);
  return {tool_ * local,
          Eigen::Vector3d(fingers_.length / 2, 0.5 * (outer - inner), fingers_.pad_width / 2)};
}

bool World::overlap(const Box& a, const Box& b) {
  return kin::boxes_overlap(a.pose, a.half, b.pose, b.half);
}

int World::graspable(double& half_width) const {
  // Between the pads as they were before this step: the pad that reaches it first pushes it.
  const double inner = std::max(finger_, last_finger_) - config_.gripper.pad_thickness;
  const Eigen::Isometry3d tool_inv = tool_.inverse();
  int best = -1;
  double best_offset = 1e9;
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    if (off_board_[i] || static_cast<int>(i) == held_) continue;
    const Block& b = blocks_[i];
    const Eigen::Vector3d p = tool_inv * b.pose.translation();
    const Eigen::Matrix3d r = tool_inv.linear() * b.pose.linear();  // block axes, tool frame
    const Eigen::Vector3d h = b.half_extents();
    // The block axis nearest the closing direction (tool y) sets the width.
    int k = 0;
    for (int c = 1; c < 3; ++c) {
      if (std::abs(r(1, c)) > std::abs(r(1, k))) k = c;
    }
    if (std::acos(std::min(1.0, std::abs(r(1, k)))) > kMaxGraspYaw) continue;
    // Its extents along the tool's x (the fingers' length) and z (the pads' width).
    double hx = 0, hz = 0;
    for (int c = 0; c < 3; ++c) {
      hx += h[c] * std::abs(r(0, c));
      hz += h[c] * std::abs(r(2, c));
    }
    const double w = h[k];
    if (std::abs(p.y()) > inner - w + 1e-4) continue;  // not between the pads
    if (std::abs(p.z()) > std::min(fingers_.pad_width / 2, hz)) continue;
    const double depth = std::min(0.0, p.x() + hx) - std::max(-fingers_.length, p.x() - hx);
    if (depth < kMinGraspDepth) continue;
    if (std::abs(p.y()) < best_offset) {
      best_offset = std::abs(p.y());
      best = static_cast<int>(i);
      half_width = w;
    }
  }
  return best;
}

void World::travel(std::size_t joint, double& lower, double& /*upper*/) const {
  if (static_cast<int>(joint) == gripper_joint_ && stop_angle_ > -1e8)
    lower = std::max(lower, stop_angle_);
}

void World::after_step(const std::vector<JointState>& joints, double /*time*/) {
  kin::JointAngles q{};
  for (std::size_t j = 0; j < q.size() && j < joints.size(); ++j) q[j] = joints[j].position;
  const double g = gripper_joint_ >= 0 && static_cast<std::size_t>(gripper_joint_) < joints.size()
                       ? joints[static_cast<std::size_t>(gripper_joint_)].position
                       : 0.0;
  step(q, g);
}

void World::step(const kin::JointAngles& q, double gripper_angle) {
  q_ = q;
  gripper_angle_ = gripper_angle;
  tool_ = fk_.fk_world(q);
  last_finger_ = finger_;
  finger_ = config_.finger_offset(gripper_angle);
  const double inner = finger_ - config_.gripper.pad_thickness;
  closing_ = finger_ < last_finger_ - 1e-7;
  int candidate = -1;  // the block between the pads the grasp rules accept
  if (held_ >= 0) {
    blocks_[static_cast<std::size_t>(held_)].pose = tool_ * tool_from_held_;
    if (riders_ > 0) carry_riders();
    if (inner > held_half_width_ + 1e-3) release();
  } else {
    double w = 0;
    const int g = graspable(w);
    candidate = g;
    if (g >= 0) {
      // A closing pad pushes it toward the middle; the pads stop on its faces.
      Block& b = blocks_[static_cast<std::size_t>(g)];
      const Eigen::Vector3d p = tool_.inverse() * b.pose.translation();
      const double excess = std::abs(p.y()) - (inner - w);
      if (excess > 0) {
        b.pose.translation() -= tool_.linear().col(1) * std::copysign(excess, p.y());
      }
      stop_angle_ = config_.horn_for_finger(w + config_.gripper.pad_thickness);
      if (inner <= w + 2e-4) grasp(static_cast<std::size_t>(g));
    } else {
      stop_angle_ = -1e9;
    }
    if (held_ < 0 && finger_ <= config_.gripper.finger_min + 1e-4) {
      if (!miss_counted_) {
        ++events_.misses;
        spdlog::debug("world: the gripper closed on nothing");
      }
      miss_counted_ = true;
    }
  }
  if (finger_ > config_.gripper.finger_min + 2e-3) miss_counted_ = false;
  knock_check(held_ < 0 ? candidate : -1);
}

void World::grasp(std::size_t i) {
  Block& b = blocks_[i];
  const Eigen::Isometry3d before = b.pose;
  Eigen::Isometry3d rel = tool_.inverse() * b.pose;
  // The pads push it to the middle and square it up: its axis nearest the closing
  // direction turns onto it.
  rel.translation().y() = 0;
  const Eigen::Matrix3d r = rel.linear();
  int k = 0;
  for (int c = 1; c < 3; ++c) {
    if (std::abs(r(1, c)) > std::abs(r(1, k))) k = c;
  }
  const Eigen::Vector3d axis = r.col(k) * (r(1, k) < 0 ? -1.0 : 1.0);
  const Eigen::Quaterniond turn =
      Eigen::Quaterniond::FromTwoVectors(axis, Eigen::Vector3d::UnitY());
  rel.linear() = turn.toRotationMatrix() * r;
  tool_from_held_ = rel;
  held_half_width_ = b.half_extents()[k];
  held_ = static_cast<int>(i);
  const int id = b.id;
  support_[i] = -1;
  under_[i] = -1;
  ++events_.grasps;
  spdlog::debug("world: block {} taken, {:.1f} mm between the pads", id, 2e3 * held_half_width_);
  b.pose = tool_ * tool_from_held_;
  pick_up_riders(before);
  // What it leaves (a block it bridged to a neighbour, say) may no longer stand.
  settle_all();
}

void World::release() {
  const std::size_t i = static_cast<std::size_t>(held_);
  Block& b = blocks_[i];
  geom::make_upright(b);
  held_ = -1;
  stop_angle_ = -1e9;
  ++events_.releases;
  spdlog::debug("world: block {} let go", b.id);
  // The riders go down with it, upright on it as they rode.
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    if (!riding_[k]) continue;
    riding_[k] = false;
    blocks_[k].pose = b.pose * held_from_[k];
    geom::make_upright(blocks_[k]);
  }
  riders_ = 0;
  settle_all();
}

}  // namespace armlab::hil
