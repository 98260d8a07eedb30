// The camera renderer's shared internals (private to hil/src): constants, the ray geometry of
// the primitives, box-filter coverage, and the inline ray lookups of the hot loops.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "armlab/hil/camera.hpp"

namespace armlab::hil::detail {

inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kMinT = 1e-6;  // [m] hits nearer than this are ignored
inline constexpr int kSub = 4;         // supersampling grid per pixel edge
// The checkerboard's print near a square's edge: a finer grid than kSub, because its corners
// are what a calibration measures, to a few hundredths of a pixel (4 x 4 leaves 0.25 px
// corner errors where 8 x 8 leaves 0.16 px; none at all, 0.8 px).
inline constexpr int kTargetSub = 8;

inline Eigen::Vector3f to_float(const std::array<std::uint8_t, 3>& c) {
  return {static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2])};
}

// Ray interval with a slab lo <= o + t d <= hi along one axis; the entering side's sign.
struct Interval {
  double t0 = -kInf, t1 = kInf;
  Eigen::Vector3d n0 = Eigen::Vector3d::Zero();  // outward normal where the ray enters
  int face0 = -1;
  [[nodiscard]] bool empty() const noexcept { return !(t0 <= t1); }
};

inline bool clip_slab(Interval& in, int axis, double o, double d, double lo, double hi) noexcept {
  if (std::abs(d) < 1e-15) return o >= lo && o <= hi;
  double ta = (lo - o) / d, tb = (hi - o) / d;
  int face = axis * 2;  // -axis face
  double sign = -1;
  if (ta > tb) {
    std::swap(ta, tb);
    face += 1;
    sign = 1;
  }
  if (ta > in.t0) {
    in.t0 = ta;
    in.n0 = Eigen::Vector3d::Zero();
    in.n0[axis] = sign;
    in.face0 = face;
  }
  in.t1 = std::min(in.t1, tb);
  return !in.empty();
}

// Interval of the ray inside an infinite circular cylinder; axis along `axis` (1: y, 2: z)
// through (ca, cb) in the other two coordinates (a, b) = (x, z) or (x, y).
inline bool cylinder_interval(const Eigen::Vector3d& o, const Eigen::Vector3d& d, int axis,
                              double ca, double cb, double radius, double& t0,
                              double& t1) noexcept {
  const int ia = 0, ib = axis == 1 ? 2 : 1;
  const double oa = o[ia] - ca, ob = o[ib] - cb;
  const double a = d[ia] * d[ia] + d[ib] * d[ib];
  const double b = 2 * (oa * d[ia] + ob * d[ib]);
  const double c = oa * oa + ob * ob - radius * radius;
  if (a < 1e-18) {
    if (c > 0) return false;
    t0 = -kInf, t1 = kInf;
    return true;
  }
  const double disc = b * b - 4 * a * c;
  if (disc < 0) return false;
  const double s = std::sqrt(disc);
  t0 = (-b - s) / (2 * a);
  t1 = (-b + s) / (2 * a);
  return true;
}

inline Eigen::Vector3d cylinder_normal(const Eigen::Vector3d& p, int axis, double ca, double cb) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  if (axis == 1) {
    n.x() = p.x() - ca, n.z() = p.z() - cb;
  } else {
    n.x() = p.x() - ca, n.y() = p.y() - cb;
  }
  return n.normalized();
}

// Intersects a convex interval with a cylinder interval; face id for the curved surface.
inline bool clip_cylinder(Interval& in, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                          int axis, double ca, double cb, double radius, int face) {
  double t0 = 0, t1 = 0;
  if (!cylinder_interval(o, d, axis, ca, cb, radius, t0, t1)) return false;
  if (t0 > in.t0) {
    in.t0 = t0;
    in.n0 = cylinder_normal(o + t0 * d, axis, ca, cb);
    in.face0 = face;
  }
  in.t1 = std::min(in.t1, t1);
  return !in.empty();
}

// Share of the interval [x - h, x + h] inside [lo, hi] (a box filter's coverage).
inline double coverage(double x, double h, double lo, double hi) noexcept {
  if (x - h >= lo && x + h <= hi) return 1.0;
  if (x + h <= lo || x - h >= hi) return 0.0;
  return (std::min(x + h, hi) - std::max(x - h, lo)) / (2 * h);
}

// Nearest integer of q (|q| well inside the range of long), without a libm call.
inline double nearest(double q) noexcept {
  return static_cast<double>(static_cast<long>(q >= 0 ? q + 0.5 : q - 0.5));
}

}  // namespace armlab::hil::detail

namespace armlab::hil {

inline Eigen::Vector2d CameraRenderer::ray_at(double u, double v) const noexcept {
  const Intrinsics& k = config_.intrinsics;
  if (rays_.empty()) return {(u - k.cx) * inv_fx_, (v - k.cy) * inv_fy_};
  // Bilinear between the table's pixel centres (u, v within [-1, width] x [-1, height]).
  const double fu = std::clamp(u + 1.0, 0.0, k.width + 0.999);
  const double fv = std::clamp(v + 1.0, 0.0, k.height + 0.999);
  const int iu = std::min(static_cast<int>(fu), k.width);
  const int iv = std::min(static_cast<int>(fv), k.height);
  const float au = static_cast<float>(fu - iu), av = static_cast<float>(fv - iv);
  const std::size_t stride = static_cast<std::size_t>(k.width + 2);
  const std::size_t i = static_cast<std::size_t>(iv) * stride + static_cast<std::size_t>(iu);
  const Eigen::Vector2f top = (1 - au) * rays_[i] + au * rays_[i + 1];
  const Eigen::Vector2f bottom = (1 - au) * rays_[i + stride] + au * rays_[i + stride + 1];
  return ((1 - av) * top + av * bottom).cast<double>();
}

// At a pixel centre ray_at's bilinear weights are exactly 1 and 0: the table's entry itself.
inline Eigen::Vector2d CameraRenderer::pixel_ray(int col, int row) const noexcept {
  if (rays_.empty()) {
    return {col_x_[static_cast<std::size_t>(col)], row_y_[static_cast<std::size_t>(row)]};
  }
  const std::size_t stride = static_cast<std::size_t>(config_.intrinsics.width + 2);
  return rays_[static_cast<std::size_t>(row + 1) * stride + static_cast<std::size_t>(col + 1)]
      .cast<double>();
}

}  // namespace armlab::hil
