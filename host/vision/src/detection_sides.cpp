// The block detector's side fit: a top face's four sides from its outline (see
// detection_parts.hpp).
#include <algorithm>
#include <array>
#include <cmath>

#include "detection_parts.hpp"

namespace armlab::host::vision::detail {

namespace {

// The visible points in the fit's frame (u, v), each on its nearest side, corners left out;
// points farther than `gate` from their side are counted but not kept.
struct SidePoints {
  std::array<std::vector<cv::Point2d>, 4> side;
  int candidates = 0;  // visible non-corner points, within the gate or not
};

SidePoints assign_to_sides(const std::vector<cv::Point2f>& pts,
                           const std::vector<std::uint8_t>& occluded, const SideFit& f,
                           double gate) {
  SidePoints out;
  const double c = std::cos(f.theta), s = std::sin(f.theta);
  const double mid_u = (f.offset[0] + f.offset[2]) / 2, half_u = (f.offset[0] - f.offset[2]) / 2;
  const double mid_v = (f.offset[1] + f.offset[3]) / 2, half_v = (f.offset[1] - f.offset[3]) / 2;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (occluded[i] != 0) continue;
    const double dx = pts[i].x - f.centre.x, dy = pts[i].y - f.centre.y;
    const double u = c * dx + s * dy, v = -s * dx + c * dy;
    std::size_t k = 0;
    double best = std::abs(u - f.offset[0]);
    for (std::size_t j = 1; j < 4; ++j) {
      const double e = std::abs((j % 2 == 0 ? u : v) - f.offset[j]);
      if (e < best) {
        best = e;
        k = j;
      }
    }
    const double along = k % 2 == 0 ? std::abs(v - mid_v) / std::max(half_v, 1e-6)
                                    : std::abs(u - mid_u) / std::max(half_u, 1e-6);
    if (along > 0.75) continue;
    ++out.candidates;
    if (best > gate) continue;
    out.side[k].emplace_back(u, v);
  }
  return out;
}

// Small rotation delta of the sides: u + delta v = d (sides 0, 2), v - delta u = d (1, 3),
// by least squares about each side's mean (in `mean`); sets each side's inliers and span.
double rotation_delta(const SidePoints& points, std::array<cv::Point2d, 4>& mean, SideFit& f) {
  double num = 0, den = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    const std::vector<cv::Point2d>& side = points.side[k];
    f.inliers[k] = static_cast<int>(side.size());
    if (side.size() < 3) continue;
    cv::Point2d m(0, 0);
    for (const auto& p : side) m += p;
    m *= 1.0 / static_cast<double>(side.size());
    mean[k] = m;
    double lo = 1e9, hi = -1e9;
    for (const auto& p : side) {
      const double du = p.x - m.x, dv = p.y - m.y;
      if (k % 2 == 0) {
        num -= du * dv;
        den += dv * dv;
      } else {
        num += dv * du;
        den += du * du;
      }
      const double a = k % 2 == 0 ? p.y : p.x;
      lo = std::min(lo, a);
      hi = std::max(hi, a);
    }
    f.span[k] = hi - lo;
  }
  return den > 1e-9 ? std::clamp(num / den, -0.2, 0.2) : 0.0;
}

}  // namespace

SideFit fit_sides(const std::vector<cv::Point2f>& pts, const std::vector<std::uint8_t>& occluded,
                  const cv::RotatedRect& rect) {
  SideFit f;
  f.theta = rect.angle * kPi / 180;
  f.centre = rect.center;
  const double hw = rect.size.width / 2, hh = rect.size.height / 2;
  f.offset = {hw, hh, -hw, -hh};
  double gate = 1e9;
  for (int iter = 0; iter < 6; ++iter) {
    const SidePoints points = assign_to_sides(pts, occluded, f, gate);
    std::array<cv::Point2d, 4> mean{};
    const double delta = rotation_delta(points, mean, f);
    double sq = 0;
    int n = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      if (points.side[k].size() < 3) continue;
      const double d = k % 2 == 0 ? mean[k].x + delta * mean[k].y : mean[k].y - delta * mean[k].x;
      f.offset[k] = d;
      for (const auto& p : points.side[k]) {
        const double r = (k % 2 == 0 ? p.x + delta * p.y : p.y - delta * p.x) - d;
        sq += r * r;
        ++n;
      }
    }
    f.theta += delta;
    f.rms = n > 0 ? std::sqrt(sq / n) : 0;
    f.inlier_share = points.candidates > 0 ? static_cast<double>(n) / points.candidates : 0;
    gate = std::max(3 * f.rms, 0.6);
  }
  return f;
}

}  // namespace armlab::host::vision::detail
