// Where a toppling block lands (world.hpp): over the edge, on the first surface it is stable
// on that is not above the level it fell from, stopped by any block standing higher.
#include <spdlog/spdlog.h>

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

bool World::topple(std::size_t i, const Eigen::Vector2d& dir) {
  Block& b = blocks_[i];
  const Block before = b;
  const double from = geom::bottom_of(b), height = b.height();
  // What rests on it falls after it: not a surface or an obstacle for it.
  for (std::size_t k = 0; k < blocks_.size(); ++k) mask_[k] = resting(k) && rests_on(k, i);
  const double yaw = landing_yaw(b, dir);
  const Eigen::Vector2d start = b.pose.translation().head<2>();
  const double reach = 3 * geom::footprint_radius(b) + 0.05;
  bool moved = false, landed = false;
  Eigen::Vector3d last = b.pose.translation();
  for (double t = kScanStep; t <= reach && !landed; t += kScanStep) {
    const Eigen::Vector2d p = start + t * dir;
    b.pose = upright_pose(p.x(), p.y(), 0, yaw);
    const geom::Polygon f = geom::footprint(b);
    double surface = 0;
    bool blocked = false;
    for (std::size_t j = 0; j < blocks_.size() && !blocked; ++j) {
      if (j == i || !resting(j) || mask_[j]) continue;
      const Block& o = blocks_[j];
      const double r = geom::footprint_radius(b) + geom::footprint_radius(o);
      if ((o.pose.translation().head<2>() - p).squaredNorm() >= r * r) continue;
      if (geom::area(geom::clip(f, geom::footprint(o))) <= kMinPatch) continue;
      const double top = geom::top_of(o);
      if (top <= from + kLevel) {
        surface = std::max(surface, top);
      } else if (geom::bottom_of(o) < from + height - kLevel) {
        blocked = true;  // standing higher than the edge it goes over: it leans there
      }
    }
    if (blocked) break;
    b.pose.translation().z() = surface + b.half_extents().z();
    last = b.pose.translation();
    moved = true;
    landed = stable_alone(i);
  }
  if (!moved) {
    b = before;
    return false;
  }
  b.pose.translation() = last;
  if (counting_ && landed) ++events_.topples;
  spdlog::debug("world: block {} topples to ({:.1f}, {:.1f}, {:.1f}) mm{}", b.id, 1e3 * last.x(),
                1e3 * last.y(), 1e3 * last.z(), landed ? "" : ", leaning on a neighbour");
  check_off_board(i);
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
