#include "world_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "armlab/common/arm_config.hpp"

namespace armlab::hil::geom {

namespace {

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// A circle's polygon (or the half toward body +y), centre c, radius r.
void arc(Polygon& p, const Eigen::Vector2d& c, double r, bool half) {
  const int n = half ? kCircleVertices / 2 : kCircleVertices;
  for (int k = 0; k <= n; ++k) {
    if (!half && k == n) break;
    const double a = 2 * kPi * k / kCircleVertices;
    p.push(c + r * Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
}

}  // namespace

Polygon footprint_local(const Block& b) noexcept {
  const Eigen::Vector3d h = b.half_extents();
  Polygon p;
  switch (b.shape) {
    case Shape::kCylinder:
      arc(p, Eigen::Vector2d::Zero(), h.x(), false);
      break;
    case Shape::kSemicircle:  // flat face at body y = -h.y, the curve toward +y
      arc(p, Eigen::Vector2d(0, -h.y()), h.x(), true);
      break;
    case Shape::kCube:
    case Shape::kArch:
      p.push({-h.x(), -h.y()});
      p.push({h.x(), -h.y()});
      p.push({h.x(), h.y()});
      p.push({-h.x(), h.y()});
      break;
  }
  return p;
}

Polygon footprint(const Block& b) noexcept {
  Polygon p = footprint_local(b);
  const double yaw = yaw_of(b.pose.linear());
  const Eigen::Rotation2Dd r(yaw);
  const Eigen::Vector2d c = b.pose.translation().head<2>();
  for (int k = 0; k < p.n; ++k) {
    auto& v = p.v[static_cast<std::size_t>(k)];
    v = c + r * v;
  }
  return p;
}

double footprint_radius(const Block& b) noexcept {
  return b.half_extents().head<2>().norm();
}

Polygon clip(const Polygon& a, const Polygon& b) noexcept {
  std::array<Polygon, 2> buf;
  buf[0] = a;
  std::size_t cur = 0;
  for (int e = 0; e < b.n && buf[cur].n > 0; ++e) {
    const Eigen::Vector2d p0 = b.v[static_cast<std::size_t>(e)];
    const Eigen::Vector2d edge = b.v[static_cast<std::size_t>((e + 1) % b.n)] - p0;
    const Polygon& in = buf[cur];
    Polygon& out = buf[1 - cur];
    out.n = 0;
    for (int k = 0; k < in.n; ++k) {
      const Eigen::Vector2d s = in.v[static_cast<std::size_t>(k)];
      const Eigen::Vector2d t = in.v[static_cast<std::size_t>((k + 1) % in.n)];
      const double ds = cross(edge, s - p0), dt = cross(edge, t - p0);
      if (ds >= 0) out.push(s);
      if ((ds >= 0) != (dt >= 0)) out.push(s + (t - s) * (ds / (ds - dt)));
    }
    cur = 1 - cur;
  }
  return buf[cur];
}

double area(const Polygon& p) noexcept {
  double a = 0;
  for (int k = 0; k < p.n; ++k) {
    a += cross(p.v[static_cast<std::size_t>(k)], p.v[static_cast<std::size_t>((k + 1) % p.n)]);
  }
  return 0.5 * a;
}

Polygon hull(Polygon pts) noexcept {
  const auto first = pts.v.begin(), last = pts.v.begin() + pts.n;
  std::sort(first, last, [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (pts.n < 3) return pts;
  Polygon h;
  std::array<Eigen::Vector2d, 2 * kMaxVertices> stack;
  int k = 0;
  const auto add = [&](const Eigen::Vector2d& p, int floor) {
    while (k >= floor + 2 &&
           cross(stack[static_cast<std::size_t>(k - 1)] - stack[static_cast<std::size_t>(k - 2)],
                 p - stack[static_cast<std::size_t>(k - 2)]) <= 1e-15)
      --k;
    stack[static_cast<std::size_t>(k++)] = p;
  };
  for (int i = 0; i < pts.n; ++i) add(pts.v[static_cast<std::size_t>(i)], 0);
  const int lower = k - 1;
  for (int i = pts.n - 2; i >= 0; --i) add(pts.v[static_cast<std::size_t>(i)], lower);
  for (int i = 0; i < k - 1; ++i) h.push(stack[static_cast<std::size_t>(i)]);
  return h;
}

double outside(const Polygon& poly, const Eigen::Vector2d& p, Eigen::Vector2d* normal) noexcept {
  double worst = -std::numeric_limits<double>::infinity();
  if (poly.n < 3) return std::numeric_limits<double>::infinity();
  for (int k = 0; k < poly.n; ++k) {
    const Eigen::Vector2d a = poly.v[static_cast<std::size_t>(k)];
    const Eigen::Vector2d e = poly.v[static_cast<std::size_t>((k + 1) % poly.n)] - a;
    if (e.squaredNorm() < 1e-18) continue;
    const Eigen::Vector2d n = Eigen::Vector2d(e.y(), -e.x()).normalized();
    const double d = n.dot(p - a);
    if (d > worst) {
      worst = d;
      if (normal != nullptr) *normal = n;
    }
  }
  return worst;
}

double mass_of(const Block& b) noexcept {
  const double s = b.size;
  switch (b.shape) {
    case Shape::kCube:
      return s * s * s;
    case Shape::kCylinder:
      return kPi / 4 * s * s * s;
    case Shape::kSemicircle:
      return kPi / 8 * s * s * s;
    case Shape::kArch:  // s x s/2 x s less a half-round tunnel of radius s/4
      return (s * s - kPi * s * s / 32) * s / 2;
  }
  return s * s * s;
}

Eigen::Vector3d com_local(const Block& b) noexcept {
  const double s = b.size;
  switch (b.shape) {
    case Shape::kSemicircle:  // a half disk's centroid lies 4r / (3 pi) from its flat face
      return {0, -s / 4 + 2 * s / (3 * kPi), 0};
    case Shape::kArch: {  // the tunnel, open at the bottom, lifts the centre of mass
      const double box = s * s, tunnel = kPi * s * s / 32;
      const double tunnel_z = -s / 2 + s / (3 * kPi);
      return {0, 0, -tunnel * tunnel_z / (box - tunnel)};
    }
    case Shape::kCube:
    case Shape::kCylinder:
      break;
  }
  return Eigen::Vector3d::Zero();
}

void make_upright(Block& b) noexcept {
  const Eigen::Matrix3d r = b.pose.linear();
  int k = 2;
  if (b.shape == Shape::kCube) {
    for (int c = 0; c < 3; ++c) {
      if (std::abs(r(2, c)) > std::abs(r(2, k))) k = c;
    }
  }
  const Eigen::Vector3d x = r.col((k + 1) % 3);
  const Eigen::Vector3d c = b.pose.translation();
  b.pose = upright_pose(c.x(), c.y(), c.z(), std::atan2(x.y(), x.x()));
}

}  // namespace armlab::hil::geom
