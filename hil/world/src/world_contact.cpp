// Knocks (world.hpp): the arm's links and fingers, and the held block with its riders, push
// the blocks they overlap out of their way; a pushed block pushes on what it is pushed into.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "armlab/common/arm_solids.hpp"
#include "armlab/hil/world.hpp"
#include "world_geometry.hpp"

namespace armlab::hil {

namespace {

constexpr double kTouch = 5e-4;   // [m] within this a box touches; deeper it pushes
constexpr int kMaxChainPush = 8;  // blocks in a row pushed on by one push

double radius(const Eigen::Vector3d& half) {
  return half.norm();
}

}  // namespace

double World::clear_along(const Box& a, const Box& b, const Eigen::Vector3d& u) {
  // b + t u overlaps a for t within the intersection, over the separating axes, of each
  // axis's overlap interval; the end of that interval is the move that clears it.
  const Eigen::Matrix3d ra = a.pose.linear(), rb = b.pose.linear();
  const Eigen::Vector3d d = b.pose.translation() - a.pose.translation();
  double hi = std::numeric_limits<double>::infinity();
  const auto axis = [&](const Eigen::Vector3d& n) {
    if (n.squaredNorm() < 1e-12) return true;
    double r = 0;
    for (int k = 0; k < 3; ++k) {
      r += a.half[k] * std::abs(n.dot(ra.col(k))) + b.half[k] * std::abs(n.dot(rb.col(k)));
    }
    const double s = d.dot(n), v = u.dot(n);
    if (std::abs(v) < 1e-12) return std::abs(s) <= r;  // this axis never separates them
    hi = std::min(hi, std::max((-r - s) / v, (r - s) / v));
    return true;
  };
  for (int k = 0; k < 3; ++k) {
    if (!axis(ra.col(k)) || !axis(rb.col(k))) return 0;  // already apart
  }
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      if (!axis(ra.col(i).cross(rb.col(k)))) return 0;
    }
  }
  return std::max(0.0, hi);
}

Eigen::Vector3d World::shortest_push(const Box& a, const Box& b) {
  std::array<Eigen::Vector3d, 6> dirs{
      a.pose.linear().col(0), a.pose.linear().col(1), a.pose.linear().col(2),
      b.pose.linear().col(0), b.pose.linear().col(1), b.pose.translation() - a.pose.translation()};
  Eigen::Vector3d best = Eigen::Vector3d::Zero();
  double best_t = std::numeric_limits<double>::infinity();
  for (Eigen::Vector3d u : dirs) {
    u.z() = 0;
    if (u.norm() < 1e-6) continue;
    u.normalize();
    for (const double sign : {1.0, -1.0}) {
      const double t = clear_along(a, b, sign * u);
      if (t < best_t) {
        best_t = t;
        best = sign * u * t;
      }
    }
  }
  return best;
}

void World::contact(std::size_t i, const Box* parts, std::size_t count, bool& touch, int& hit,
                    Box& pusher) const {
  const Box box = box_of(blocks_[i]);
  Box grown = box, shrunk = box;
  grown.half.array() += kTouch;
  shrunk.half.array() -= kTouch;
  const auto test = [&](const Box& p, bool carried) {
    const double r = radius(p.half) + radius(grown.half);
    if ((p.pose.translation() - box.pose.translation()).squaredNorm() >= r * r) return false;
    if (!overlap(p, grown)) return false;
    touch = true;
    if (!overlap(p, shrunk)) return false;
    if (carried) {
      // Lowered onto it from above, the vertical overlap the smaller: a placing.
      const Eigen::Matrix3d& rp = p.pose.linear();
      double below = 0;
      for (int k = 0; k < 3; ++k) below += p.half[k] * std::abs(rp(2, k));
      const double top = box.pose.translation().z() + box.half.z();
      const double vertical = top - (p.pose.translation().z() - below);
      if (p.pose.translation().z() > top && vertical < shortest_push(p, shrunk).norm())
        return false;
    }
    pusher = p;
    return true;
  };
  touch = false;
  hit = -1;
  for (std::size_t p = 0; p < count; ++p) {
    if (test(parts[p], false)) {
      hit = static_cast<int>(p);
      return;
    }
  }
  if (held_ < 0 || riding_[i]) return;
  for (std::size_t c = 0; c < blocks_.size(); ++c) {
    if ((static_cast<int>(c) == held_ || riding_[c]) && test(box_of(blocks_[c]), true)) {
      hit = static_cast<int>(count + c);
      return;
    }
  }
}

void World::knock_check(int candidate) {
  if (blocks_.empty()) return;
  // The links (arm_solids, their fingers left to the grasp rules' own) and the fingers.
  const std::vector<kin::Solid> solids =
      kin::arm_solids(fk_, q_, finger_ - config_.gripper.pad_thickness);
  std::array<Box, kin::kArmSolids> parts;
  std::size_t count = 0;
  for (const kin::Solid& s : solids) {
    if (s.part != kin::Solid::Part::kFinger) parts[count++] = {s.pose, s.half_extents};
  }
  parts[count++] = finger_box(-1);
  parts[count++] = finger_box(+1);
  bool moved = false;
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    if (static_cast<int>(i) == held_ || off_board_[i] || static_cast<int>(i) == candidate) {
      touching_[i] = false;
      continue;
    }
    bool touch = false;
    int hit = -1;
    Box pusher;
    contact(i, parts.data(), count, touch, hit, pusher);
    if (hit >= 0 && !touching_[i]) {
      ++events_.knocks;
      // The parts in arm_solids' order, the fingers (the grasp's) last.
      static constexpr std::array<const char*, 8> kPartNames{
          "base",  "shoulder bracket", "upper arm", "forearm",
          "wrist", "gripper",          "finger",    "finger"};
      const auto h = static_cast<std::size_t>(hit);
      const Eigen::Vector3d at = blocks_[i].pose.translation() * 1e3;
      const Eigen::Vector3d tool = tool_.translation() * 1e3;
      spdlog::debug(
          "world: the {} knocks block {} at ({:.1f}, {:.1f}, {:.1f}) mm, the tool at ({:.1f}, "
          "{:.1f}, {:.1f}) mm, the fingers {:.1f} mm apart",
          h < count ? (h < kPartNames.size() ? kPartNames[h] : "arm") : "held block", blocks_[i].id,
          at.x(), at.y(), at.z(), tool.x(), tool.y(), tool.z(), 2e3 * finger_);
    }
    // One knock per touch: counted at its first push, until the parts are apart again.
    touching_[i] = touch && (touching_[i] || hit >= 0);
    if (hit < 0) continue;
    if (riding_[i]) drop_rider(i, false);
    // Out of each part in turn: pushed out of one it may be in another.
    for (int round = 0; round < 4 && hit >= 0; ++round) {
      push_out(i, pusher, 0);
      if (off_board_[i]) break;
      bool again = false;
      contact(i, parts.data(), count, again, hit, pusher);
    }
    moved = true;
  }
  if (moved) settle_all();
}

void World::push_out(std::size_t i, const Box& pusher, int depth, const Eigen::Vector3d* along) {
  Box box = box_of(blocks_[i]);
  box.half.array() -= kTouch;
  Eigen::Vector3d by =
      along != nullptr ? *along * clear_along(pusher, box, *along) : shortest_push(pusher, box);
  if (by.norm() > 1e-12) by += by.normalized() * 1e-4;
  shove(i, by, depth);
}

void World::shove(std::size_t i, const Eigen::Vector3d& by, int depth) {
  move_with_load(i, by);
  check_off_board(i);
  if (depth >= kMaxChainPush || off_board_[i]) return;
  // Pushed into a neighbour: that one is pushed on in turn.
  for (std::size_t m = 0; m < blocks_.size(); ++m) {
    if (m != i && !(resting(m) && rests_on(m, i))) continue;
    // Overlapping by more than the touch margin on both (what pushing clears): pushed out of
    // the whole of the mover.
    const Box mover = box_of(blocks_[m]);
    Box inner = mover;
    inner.half.array() -= kTouch;
    for (std::size_t j = 0; j < blocks_.size(); ++j) {
      if (j == m || j == i || !resting(j) || rests_on(j, i)) continue;
      Box other = box_of(blocks_[j]);
      other.half.array() -= kTouch;
      const double r = radius(mover.half) + radius(other.half);
      if ((mover.pose.translation() - other.pose.translation()).squaredNorm() >= r * r) continue;
      if (overlap(inner, other)) push_out(j, mover, depth + 1);
    }
  }
}

void World::move_with_load(std::size_t i, const Eigen::Vector3d& by) {
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    if (k != i && resting(k) && rests_on(k, i)) blocks_[k].pose.translation() += by;
  }
  blocks_[i].pose.translation() += by;
}

}  // namespace armlab::hil
