// Where a toppling block lands (world.hpp): over the edge, on the first surface it is stable
// on that is not above the level it fell from, stopped by any block standing higher.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "armlab/hil/world.hpp"
#include "world_geometry.hpp"

namespace armlab::hil {

namespace {

constexpr double kMinPatch = 1e-8;  // [m^2] as in world_settle.cpp
constexpr double kScanStep = 1e-3;  // [m]

// The yaw a block lands at: a cube turned a quarter about the edge it goes over (direction
// `dir`) stands on another face, its yaw that of its most nearly horizontal axis; other
// shapes keep theirs.
double landing_yaw(const Block& b, const Eigen::Vector2d& dir) {
  if (b.shape != Shape::kCube) return yaw_of(b.pose.linear());
  const Eigen::Vector3d edge = Eigen::Vector3d::UnitZ().cross(Eigen::Vector3d(dir.x(), dir.y(), 0));
  const Eigen::Matrix3d turned =
      Eigen::AngleAxisd(kPi / 2, edge).toRotationMatrix() * b.pose.linear();
  int flat = 0;
  for (int k = 1; k < 3; ++k) {
    if (std::abs(turned(2, k)) < std::abs(turned(2, flat))) flat = k;
  }
  const Eigen::Vector3d x = turned.col(flat);
  return std::atan2(x.y(), x.x());
}

}  // namespace

World::Spot World::spot_for(std::size_t i, double from, double& surface) const {
  const Block& b = blocks_[i];
  const Eigen::Vector2d p = b.pose.translation().head<2>();
  const geom::Polygon f = geom::footprint(b);
  surface = 0;
  Spot spot = Spot::kFree;
  for (std::size_t j = 0; j < blocks_.size(); ++j) {
    if (j == i || !resting(j) || mask_[j]) continue;
    const Block& o = blocks_[j];
    const double r = geom::footprint_radius(b) + geom::footprint_radius(o);
    if ((o.pose.translation().head<2>() - p).squaredNorm() >= r * r) continue;
    if (geom::area(geom::clip(f, geom::footprint(o))) <= kMinPatch) continue;
    const double top = geom::top_of(o);
    if (top <= from + kLevel) {
      surface = std::max(surface, top);
      if (left_[j]) spot = Spot::kStillOn;
    } else if (geom::bottom_of(o) < from + b.height() - kLevel) {
      return Spot::kBlocked;  // standing higher than the edge it goes over
    }
  }
  return spot;
}

bool World::load_clear(std::size_t i, const Eigen::Vector3d& shift) const {
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    if (!mask_[k]) continue;
    Block m = blocks_[k];
    m.pose.translation() += shift;
    const geom::Polygon f = geom::footprint(m);
    for (std::size_t j = 0; j < blocks_.size(); ++j) {
      if (j == i || mask_[j] || !resting(j)) continue;
      const Block& o = blocks_[j];
      const double r = geom::footprint_radius(m) + geom::footprint_radius(o);
      if ((o.pose.translation() - m.pose.translation()).head<2>().squaredNorm() >= r * r) continue;
      const double gap = std::min(geom::top_of(m), geom::top_of(o)) -
                         std::max(geom::bottom_of(m), geom::bottom_of(o));
      if (gap > kLevel && geom::area(geom::clip(f, geom::footprint(o))) > kMinPatch) return false;
    }
  }
  return true;
}

bool World::topple(std::size_t i, const Eigen::Vector2d& dir) {
  Block& b = blocks_[i];
  const Block before = b;
  const double from = geom::bottom_of(b);
  // What rests on it goes over with it; what it rests on it leaves: it lands only where it
  // touches none of those.
  const geom::Polygon f0 = geom::footprint(b);
  double load_mass = 0;
  Eigen::Vector3d load_sum = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    mask_[k] = k != i && resting(k) && rests_on(k, i);
    left_[k] = k != i && resting(k) && std::abs(geom::top_of(blocks_[k]) - from) <= kLevel &&
               geom::area(geom::clip(f0, geom::footprint(blocks_[k]))) > kMinPatch;
    if (!mask_[k]) continue;
    load_mass += geom::mass_of(blocks_[k]);
    load_sum += geom::mass_of(blocks_[k]) * geom::com_of(blocks_[k]);
  }
  const double yaw = landing_yaw(b, dir), mass = geom::mass_of(b);
  const Eigen::Vector3d start = b.pose.translation();
  const double reach = 3 * geom::footprint_radius(b) + 0.05;
  bool landed = false;
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  for (double t = kScanStep; t <= reach && !landed; t += kScanStep) {
    const Eigen::Vector2d p = start.head<2>() + t * dir;
    b.pose = upright_pose(p.x(), p.y(), 0, yaw);
    double surface = 0;
    const Spot spot = spot_for(i, from, surface);
    // Stopped by a block standing higher: it leans on that one where it is, held up by it.
    if (spot == Spot::kBlocked) break;
    b.pose.translation().z() = surface + b.half_extents().z();
    if (spot == Spot::kStillOn && surface > from - kLevel) continue;
    shift = b.pose.translation() - start;
    if (!load_clear(i, shift)) break;
    // Where it and its load stand over its new support.
    const Eigen::Vector3d com =
        (mass * geom::com_of(b) + load_sum + load_mass * shift) / (mass + load_mass);
    int primary = -1;
    landed = surface < kLevel ||
             geom::outside(support_region(i, primary), com.head<2>()) <= -kSupportMargin;
  }
  if (!landed) {
    b = before;
    return false;
  }
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    if (mask_[k]) blocks_[k].pose.translation() += shift;
  }
  if (counting_) ++events_.topples;
  const Eigen::Vector3d at = b.pose.translation();
  spdlog::debug("world: block {} topples to ({:.1f}, {:.1f}, {:.1f}) mm", b.id, 1e3 * at.x(),
                1e3 * at.y(), 1e3 * at.z());
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    if (k == i || mask_[k]) check_off_board(k);
  }
  return true;
}

void World::check_off_board(std::size_t i) {
  Block& b = blocks_[i];
  const Eigen::Vector3d c = b.pose.translation();
  if (board_.on_board(c.x(), c.y())) return;
  if (!off_board_[i]) {
    ++events_.off_board;
    spdlog::debug("world: block {} ends off the board", b.id);
  }
  off_board_[i] = true;
  support_[i] = -1;
  under_[i] = -1;
  b.pose.translation().z() = -b.half_extents().z() - 0.05;  // on the floor beside the board
}

}  // namespace armlab::hil
