// Blocks riding on the held block (world.hpp): carried with it while each one's centre of
// mass, with its load, stays over its support's top face and that face tilts less than the
// friction angle; otherwise they come off and fall.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "armlab/hil/world.hpp"
#include "world_geometry.hpp"

namespace armlab::hil {

void World::pick_up_riders(const Eigen::Isometry3d& held_before) {
  const std::size_t h = static_cast<std::size_t>(held_);
  riders_ = 0;
  // What rested on it before it was taken, directly or higher up (under_ is from the last
  // settling, when it still rested).
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    if (k == h || !placed_[k] || off_board_[k] || !rests_on(k, h)) continue;
    riding_[k] = true;
    held_from_[k] = held_before.inverse() * blocks_[k].pose;
    ++riders_;
  }
  if (riders_ > 0) carry_riders();
}

void World::carry_riders() {
  const Eigen::Isometry3d& held_pose = blocks_[static_cast<std::size_t>(held_)].pose;
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    if (riding_[k]) blocks_[k].pose = held_pose * held_from_[k];
  }
  bool dropped = false;
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    if (riding_[k] && !ride_holds(k)) {
      drop_rider(k, true);
      dropped = true;
    }
  }
  if (dropped) settle_all();
}

bool World::ride_holds(std::size_t k) const {
  const int s = under_[k];
  if (s < 0) return false;
  const Block& support = blocks_[static_cast<std::size_t>(s)];
  const Block& rider = blocks_[k];
  double mass = 0;
  const Eigen::Vector3d com = load_com(k, mass);
  // In the support's frame: gravity, and the centre of mass seen along it on the top face.
  const Eigen::Isometry3d inv = support.pose.inverse();
  const Eigen::Vector3d g = inv.linear() * -Eigen::Vector3d::UnitZ();
  if (-g.z() < std::cos(kMaxRideTilt)) return false;  // it slides off
  const double top = support.half_extents().z();
  const Eigen::Vector3d local = inv * com;
  const Eigen::Vector3d on_face = local + g * ((top - local.z()) / g.z());
  // The contact patch: the rider's footprint on the support's top face.
  const Eigen::Isometry3d rel = inv * rider.pose;
  const Eigen::Rotation2Dd turn(std::atan2(rel.linear()(1, 0), rel.linear()(0, 0)));
  geom::Polygon f = geom::footprint_local(rider);
  for (int v = 0; v < f.n; ++v) {
    auto& p = f.v[static_cast<std::size_t>(v)];
    p = rel.translation().head<2>() + turn * p;
  }
  const geom::Polygon patch = geom::clip(f, geom::footprint_local(support));
  return geom::outside(patch, on_face.head<2>()) <= -kSupportMargin;
}

void World::drop_rider(std::size_t k, bool count) {
  const Block& held = blocks_[static_cast<std::size_t>(held_)];
  // Downhill off a tilted face, else away from the held block's centre.
  Eigen::Vector3d along = held.pose.linear().col(2);
  along.z() = 0;
  if (along.norm() < std::sin(kMaxRideTilt / 2)) {
    along = blocks_[k].pose.translation() - held.pose.translation();
    along.z() = 0;
  }
  along = along.norm() > 1e-9 ? along.normalized() : Eigen::Vector3d::UnitX();
  // It and what rides on it come off, upright where they are.
  for (std::size_t j = 0; j < blocks_.size(); ++j) {
    if (!riding_[j] || (j != k && !rests_on(j, k))) continue;
    riding_[j] = false;
    --riders_;
    geom::make_upright(blocks_[j]);
    if (count && counting_) ++events_.topples;
    spdlog::debug("world: block {} comes off the held block", blocks_[j].id);
  }
  // Clear of the held block and its riders before it falls: the column it falls down.
  Box column = box_of(blocks_[k]);
  const double top = column.pose.translation().z() + column.half.z();
  column.pose.translation().z() = top / 2;
  column.half.z() = top / 2;
  column.half.head<2>().array() -= 5e-4;
  double t = 0;
  for (std::size_t c = 0; c < blocks_.size(); ++c) {
    if (static_cast<int>(c) == held_ || riding_[c]) {
      t = std::max(t, clear_along(box_of(blocks_[c]), column, along));
    }
  }
  shove(k, along * (t + 1e-4), 0);
}

}  // namespace armlab::hil
