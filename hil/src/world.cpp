#include "armlab/hil/world.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <sstream>

#include "armlab/common/error.hpp"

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
  const std::vector<int> old_support = support_;
  const std::vector<bool> old_off = off_board_, old_touching = touching_;
  const int old_held = held_;
  const WorldEvents old_events = events_;
  try {
    load_checked(std::move(blocks));
  } catch (...) {
    blocks_ = old_blocks;
    support_ = old_support;
    off_board_ = old_off;
    touching_ = old_touching;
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
  support_.assign(blocks_.size(), -1);
  off_board_.assign(blocks_.size(), false);
  touching_.assign(blocks_.size(), false);
  held_ = -1;
  stop_angle_ = -1e9;
  // Settle from the bottom up: each falls onto what is already settled under it.
  std::vector<std::size_t> order(blocks_.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return blocks_[a].pose.translation().z() - blocks_[a].half_extents().z() <
           blocks_[b].pose.translation().z() - blocks_[b].half_extents().z();
  });
  std::vector<bool> placed(blocks_.size(), false);
  for (const std::size_t i : order) {
    // Upright at the given yaw, falling from where it was given.
    Block& b = blocks_[i];
    const Eigen::Vector3d c = b.pose.translation();
    b.pose = upright_pose(c.x(), c.y(), c.z(), yaw_of(b.pose.linear()));
    for (std::size_t j = 0; j < blocks_.size(); ++j) {
      if (!placed[j] || support_[i] >= 0) continue;
      const double top_j = blocks_[j].pose.translation().z() + blocks_[j].half_extents().z();
      const double bottom_i = c.z() - b.half_extents().z();
      if (footprints_overlap(b, blocks_[j], 5e-4) && bottom_i < top_j - 2e-3) {
        throw Error("block " + std::to_string(b.id) + " overlaps block " +
                    std::to_string(blocks_[j].id));
      }
    }
    settle(i, false);
    placed[i] = true;
  }
  spdlog::debug("world: {} blocks loaded", blocks_.size());
}

std::vector<BlockTruth> World::truth() const {
  std::vector<BlockTruth> out;
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    BlockTruth t;
    t.block = blocks_[i];
    t.held = static_cast<int>(i) == held_;
    t.off_board = off_board_[i];
    t.support = support_[i];
    if (t.held || t.off_board) {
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
  // Separating axis test of two oriented boxes: 3 + 3 face normals and 9 edge products.
  const Eigen::Matrix3d ra = a.pose.linear(), rb = b.pose.linear();
  const Eigen::Vector3d d = b.pose.translation() - a.pose.translation();
  const auto separated = [&](const Eigen::Vector3d& n) {
    if (n.squaredNorm() < 1e-12) return false;
    double r = 0;
    for (int k = 0; k < 3; ++k) {
      r += a.half[k] * std::abs(n.dot(ra.col(k))) + b.half[k] * std::abs(n.dot(rb.col(k)));
    }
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
  if (held_ >= 0) {
    blocks_[static_cast<std::size_t>(held_)].pose = tool_ * tool_from_held_;
    if (inner > held_half_width_ + 1e-3) release();
  } else {
    double w = 0;
    const int g = graspable(w);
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
  knock_check();
}

void World::grasp(std::size_t i) {
  Block& b = blocks_[i];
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
  ++events_.grasps;
  spdlog::debug("world: block {} taken, {:.1f} mm between the pads", id, 2e3 * held_half_width_);
  b.pose = tool_ * tool_from_held_;
  drop_dependents(id, 0);
}

void World::release() {
  const std::size_t i = static_cast<std::size_t>(held_);
  Block& b = blocks_[i];
  // Upright: the body axis nearest vertical becomes z (cubes look the same either way).
  const Eigen::Matrix3d r = b.pose.linear();
  int k = 2;
  for (int c = 0; c < 3; ++c) {
    if (std::abs(r(2, c)) > std::abs(r(2, k))) k = c;
  }
  const Eigen::Vector3d x = r.col((k + 1) % 3);
  const Eigen::Vector3d c = b.pose.translation();
  b.pose = upright_pose(c.x(), c.y(), c.z(), std::atan2(x.y(), x.x()));
  held_ = -1;
  stop_angle_ = -1e9;
  ++events_.releases;
  spdlog::debug("world: block {} let go", b.id);
  settle(i, true);
}

double World::support_under(std::size_t i, int& support) const {
  const Block& b = blocks_[i];
  const double centre_z = b.pose.translation().z();
  double top = 0;
  support = -1;
  // The highest top under the block's footprint; among blocks whose tops are level with it
  // (within 1 mm: the block rests on all of them), the one whose face holds the block's
  // centre of mass best, so that a block overlapping a neighbour's corner is not judged
  // against that corner.
  double best_outside = 1e9;  // [m] how far the centre lies outside the support's top face
  const Eigen::Vector3d c = b.pose.translation();
  for (std::size_t j = 0; j < blocks_.size(); ++j) {
    if (j == i || off_board_[j] || static_cast<int>(j) == held_) continue;
    const Block& o = blocks_[j];
    const double o_top = o.pose.translation().z() + o.half_extents().z();
    if (o_top > centre_z) continue;  // not below it
    if (!footprints_overlap(b, o, 1e-4)) continue;
    const Eigen::Vector3d local = o.pose.inverse() * c;
    const Eigen::Vector3d oh = o.half_extents();
    const double outside = std::max(std::abs(local.x()) - oh.x(), std::abs(local.y()) - oh.y());
    if (o_top > top + 1e-3 || (o_top > top - 1e-3 && outside < best_outside)) {
      top = std::max(top, o_top);
      support = o.id;
      best_outside = outside;
    }
  }
  return top;
}

void World::settle(std::size_t i, bool count_topple, int depth) {
  Block& b = blocks_[i];
  int sup = -1;
  const double top = support_under(i, sup);
  Eigen::Vector3d c = b.pose.translation();
  c.z() = top + b.half_extents().z();
  b.pose.translation() = c;
  support_[i] = sup;
  if (sup >= 0 && depth < 4) {
    const Block& s = blocks_[static_cast<std::size_t>(index_of(sup))];
    const Eigen::Vector3d local = s.pose.inverse() * c;
    const Eigen::Vector3d sh = s.half_extents();
    if (std::abs(local.x()) > sh.x() - kSupportMargin ||
        std::abs(local.y()) > sh.y() - kSupportMargin) {
      // Tips over the edge: lands beside the support, turned a quarter about the edge.
      Eigen::Vector3d d = c - s.pose.translation();
      d.z() = 0;
      d = d.norm() > 1e-9 ? d.normalized() : Eigen::Vector3d::UnitX();
      const Eigen::Vector3d beside =
          s.pose.translation() + d * (sh.head<2>().norm() + b.half_extents().x() + 2e-3);
      const Eigen::Vector3d edge = Eigen::Vector3d::UnitZ().cross(d);
      const Eigen::Matrix3d turned =
          Eigen::AngleAxisd(kPi / 2, edge).toRotationMatrix() * b.pose.linear();
      // A cube turned a quarter still stands on a face: upright again, its yaw that of its
      // most nearly horizontal axis.
      int flat = 0;
      for (int k = 1; k < 3; ++k) {
        if (std::abs(turned(2, k)) < std::abs(turned(2, flat))) flat = k;
      }
      const Eigen::Vector3d x = turned.col(flat);
      b.pose =
          upright_pose(beside.x(), beside.y(), s.pose.translation().z(), std::atan2(x.y(), x.x()));
      if (count_topple) {
        ++events_.topples;
        spdlog::debug("world: block {} topples off block {}", b.id, s.id);
      }
      settle(i, count_topple, depth + 1);
      return;
    }
  }
  if (!board_.on_board(c.x(), c.y())) {
    if (!off_board_[i]) {
      ++events_.off_board;
      spdlog::debug("world: block {} ends off the board", b.id);
    }
    off_board_[i] = true;
    support_[i] = -1;
    b.pose.translation().z() = -b.half_extents().z() - 0.05;  // on the floor beside the board
  }
}

void World::drop_dependents(int id, int depth) {
  if (depth > 10) return;
  for (std::size_t j = 0; j < blocks_.size(); ++j) {
    if (support_[j] != id || static_cast<int>(j) == held_) continue;
    support_[j] = -1;
    const int jid = blocks_[j].id;
    settle(j, true, 0);
    drop_dependents(jid, depth + 1);
  }
}

void World::knock_check() {
  if (blocks_.empty()) return;
  double w = 0;
  const int grasp_candidate = held_ < 0 ? graspable(w) : -1;
  const Box fingers[2] = {finger_box(-1), finger_box(+1)};
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    if (static_cast<int>(i) == held_ || off_board_[i]) continue;
    Box box = box_of(blocks_[i]);
    box.half.array() -= 5e-4;  // touching is not pushing
    int hit = -1;
    for (int f = 0; f < 2; ++f) {
      if (overlap(fingers[f], box)) hit = f;
    }
    if (hit < 0 || static_cast<int>(i) == grasp_candidate) {
      touching_[i] = false;
      continue;
    }
    if (!touching_[i]) {
      ++events_.knocks;
      spdlog::debug("world: a finger knocks block {}", blocks_[i].id);
    }
    touching_[i] = true;
    // Pushed out of the finger's way, horizontally.
    Block& b = blocks_[i];
    Eigen::Vector3d d = b.pose.translation() - fingers[hit].pose.translation();
    d.z() = 0;
    d = d.norm() > 1e-9 ? d.normalized() : Eigen::Vector3d::UnitX();
    for (int k = 0; k < 60; ++k) {
      b.pose.translation() += d * 1e-3;
      box = box_of(b);
      box.half.array() -= 5e-4;
      if (!overlap(fingers[hit], box)) break;
    }
    const int id = b.id;
    settle(i, true, 0);
    drop_dependents(id, 0);
  }
}

}  // namespace armlab::hil
