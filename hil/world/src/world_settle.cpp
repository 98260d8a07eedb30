// The world's support and stability rules (world.hpp): what each block rests on, whether
// the load above every support stands, falls and topples.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "armlab/hil/world.hpp"
#include "world_geometry.hpp"

namespace armlab::hil {

namespace {

constexpr double kMinPatch = 1e-8;  // [m^2] footprints meeting over less do not touch
constexpr int kMaxChain = 64;       // a support chain longer than this is a bug

// Whether two blocks' footprint circles meet (the cheap test before the polygons).
bool near(const Block& a, const Block& b) {
  const double r = geom::footprint_radius(a) + geom::footprint_radius(b);
  return (a.pose.translation().head<2>() - b.pose.translation().head<2>()).squaredNorm() < r * r;
}

bool meet(const geom::Polygon& a, const geom::Polygon& b) {
  return geom::area(geom::clip(a, b)) > kMinPatch;
}

}  // namespace

bool World::resting(std::size_t j) const noexcept {
  return placed_[j] && !off_board_[j] && static_cast<int>(j) != held_ && !riding_[j];
}

double World::landing_height(std::size_t i) const {
  const Block& b = blocks_[i];
  const double centre = b.pose.translation().z();
  const geom::Polygon f = geom::footprint(b);
  double top = 0;
  for (std::size_t j = 0; j < blocks_.size(); ++j) {
    if (j == i || !resting(j)) continue;
    const Block& o = blocks_[j];
    const double t = geom::top_of(o);
    if (t > centre || t <= top || !near(b, o)) continue;
    if (meet(f, geom::footprint(o))) top = t;
  }
  return top;
}

geom::Polygon World::support_region(std::size_t i, int& primary) const {
  const Block& b = blocks_[i];
  const double bottom = geom::bottom_of(b);
  primary = -1;
  geom::Polygon points;
  if (bottom < kLevel) return points;  // on the board
  const geom::Polygon f = geom::footprint(b);
  const Eigen::Vector2d com = geom::com_of(b).head<2>();
  double best = 1e9;
  for (std::size_t j = 0; j < blocks_.size(); ++j) {
    if (j == i || !resting(j)) continue;
    const Block& o = blocks_[j];
    if (std::abs(geom::top_of(o) - bottom) > kLevel || !near(b, o)) continue;
    const geom::Polygon fo = geom::footprint(o);
    const geom::Polygon patch = geom::clip(f, fo);
    if (geom::area(patch) <= kMinPatch) continue;
    // The support is the block whose face holds the centre of mass best, so that a block
    // overlapping a neighbour's corner is not judged against that corner.
    const double out = geom::outside(fo, com);
    if (out < best) {
      best = out;
      primary = static_cast<int>(j);
    }
    if (points.n + patch.n > geom::kMaxVertices) points = geom::hull(points);
    for (int k = 0; k < patch.n; ++k) points.push(patch.v[static_cast<std::size_t>(k)]);
  }
  return geom::hull(points);
}

bool World::rests_on(std::size_t k, std::size_t i) const {
  int s = under_[k];
  for (int step = 0; s >= 0 && step < kMaxChain; ++step) {
    if (static_cast<std::size_t>(s) == i) return true;
    s = under_[static_cast<std::size_t>(s)];
  }
  return false;
}

Eigen::Vector3d World::load_com(std::size_t i, double& mass) const {
  mass = geom::mass_of(blocks_[i]);
  Eigen::Vector3d sum = mass * geom::com_of(blocks_[i]);
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    if (k == i || !(resting(k) || riding_[k]) || !rests_on(k, i)) continue;
    const double m = geom::mass_of(blocks_[k]);
    sum += m * geom::com_of(blocks_[k]);
    mass += m;
  }
  return sum / mass;
}

void World::refresh_supports() {
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    if (!resting(i)) continue;
    int p = -1;
    (void)support_region(i, p);
    under_[i] = p;
    support_[i] = p >= 0 ? blocks_[static_cast<std::size_t>(p)].id : -1;
  }
}

void World::settle_all() {
  const int passes = 4 * static_cast<int>(blocks_.size()) + 16;
  for (int pass = 0; pass < passes; ++pass) {
    if (!settle_pass()) return;
  }
  spdlog::warn("world: blocks still moving after {} settling passes", passes);
}

bool World::settle_pass() {
  refresh_supports();
  order_.clear();
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    if (resting(i)) order_.push_back(i);
  }
  std::sort(order_.begin(), order_.end(), [&](std::size_t a, std::size_t b) {
    return geom::bottom_of(blocks_[a]) < geom::bottom_of(blocks_[b]);
  });
  // Falls first, lowest first; then the lowest support whose load does not stand.
  for (const std::size_t i : order_) {
    if (std::abs(geom::bottom_of(blocks_[i]) - landing_height(i)) > 1e-7) {
      fall(i);
      return true;
    }
  }
  for (const std::size_t i : order_) {
    if (geom::bottom_of(blocks_[i]) < kLevel) continue;
    int primary = -1;
    const geom::Polygon region = support_region(i, primary);
    double mass = 0;
    const Eigen::Vector3d com = load_com(i, mass);
    Eigen::Vector2d dir = Eigen::Vector2d::UnitX();
    if (primary >= 0) {
      const Eigen::Vector2d d =
          com.head<2>() - blocks_[static_cast<std::size_t>(primary)].pose.translation().head<2>();
      if (d.norm() > 1e-9) dir = d.normalized();
    }
    if (geom::outside(region, com.head<2>(), &dir) > -kSupportMargin && topple(i, dir)) return true;
  }
  return false;
}

void World::fall(std::size_t i) {
  Block& b = blocks_[i];
  const double by = landing_height(i) - geom::bottom_of(b);
  // Its load falls with it, unless a part of the load would meet something on the way.
  bool together = true;
  for (std::size_t k = 0; k < blocks_.size() && together; ++k) {
    if (k == i || !resting(k) || !rests_on(k, i)) continue;
    const Block& m = blocks_[k];
    const double bottom = geom::bottom_of(m), to = bottom + by;
    const geom::Polygon f = geom::footprint(m);
    for (std::size_t j = 0; j < blocks_.size() && together; ++j) {
      if (j == i || !resting(j) || j == k || rests_on(j, i) || !near(m, blocks_[j])) continue;
      const double t = geom::top_of(blocks_[j]);
      if (t > to + 1e-7 && t <= bottom + kLevel && meet(f, geom::footprint(blocks_[j])))
        together = false;
    }
  }
  if (together) {
    for (std::size_t k = 0; k < blocks_.size(); ++k) {
      if (k != i && resting(k) && rests_on(k, i)) blocks_[k].pose.translation().z() += by;
    }
  }
  b.pose.translation().z() += by;
}

bool World::stable_alone(std::size_t i) const {
  const Block& b = blocks_[i];
  if (geom::bottom_of(b) < kLevel) return true;
  int primary = -1;
  const geom::Polygon region = support_region(i, primary);
  return geom::outside(region, geom::com_of(b).head<2>()) <= -kSupportMargin;
}

}  // namespace armlab::hil
