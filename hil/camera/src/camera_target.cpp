// The camera renderer's checkerboard target: its plate as a primitive and its print, one
// sample inside a square and supersampled near a square's edge.
#include <cmath>

#include "armlab/hil/camera.hpp"
#include "camera_detail.hpp"

namespace armlab::hil {

using detail::kTargetSub;

void CameraRenderer::add_target(const Checkerboard& t) {
  const double s = t.square;
  target_.square = s;
  target_.x_min = -s, target_.x_max = t.inner_cols * s;
  target_.y_min = -s, target_.y_max = t.inner_rows * s;
  // The plate: a box around the squares and their margin, its -z face the print (z = 0).
  const Eigen::Vector3d half((target_.x_max - target_.x_min) / 2 + t.margin,
                             (target_.y_max - target_.y_min) / 2 + t.margin, t.thickness / 2);
  const Eigen::Vector3d centre((target_.x_min + target_.x_max) / 2,
                               (target_.y_min + target_.y_max) / 2, t.thickness / 2);
  target_.board_from_cam = t.world_from_board.linear().transpose() * world_rot_cam_;
  target_.origin = t.world_from_board.inverse() * centre_;
  add_primitive(Kind::kTarget, t.world_from_board * Eigen::Translation3d(centre), half,
                config_.tag_white_bgr);
}

bool CameraRenderer::target_plane(const Eigen::Vector2d& ray, double& x, double& y) const noexcept {
  const Eigen::Vector3d d = target_.board_from_cam * Eigen::Vector3d(ray.x(), ray.y(), 1.0);
  if (std::abs(d.z()) < 1e-12) return false;
  const double t = -target_.origin.z() / d.z();
  if (!(t > 0)) return false;
  x = target_.origin.x() + t * d.x();
  y = target_.origin.y() + t * d.y();
  return true;
}

Eigen::Vector3f CameraRenderer::target_point(double x, double y) const noexcept {
  const Target& t = target_;
  if (x < t.x_min || x >= t.x_max || y < t.y_min || y >= t.y_max) return white_f_;  // margin
  const double inv = 1.0 / t.square;
  // Square (a, b) with a = floor(x / square) + 1 (camera.hpp): black where a + b is even.
  const long a = static_cast<long>(std::floor(x * inv)) + 1;
  const long b = static_cast<long>(std::floor(y * inv)) + 1;
  return (a + b) % 2 == 0 ? black_f_ : white_f_;
}

Eigen::Vector3f CameraRenderer::target_pixel(int col, int row) const noexcept {
  const Target& t = target_;
  double x = 0, y = 0, xu = 0, yu = 0, xv = 0, yv = 0;
  const bool centre_hit = target_plane(ray_at(col, row), x, y);
  // The pixel's footprint on the print from its neighbours' rays (distortion included).
  if (centre_hit && target_plane(ray_at(col + 1, row), xu, yu) &&
      target_plane(ray_at(col, row + 1), xv, yv)) {
    const double hx = 0.5 * (std::abs(xu - x) + std::abs(xv - x));
    const double hy = 0.5 * (std::abs(yu - y) + std::abs(yv - y));
    const double reach = std::hypot(hx, hy) * 1.5;  // [m] beyond the footprint, rotated
    if (x < t.x_min - reach || x > t.x_max + reach || y < t.y_min - reach || y > t.y_max + reach)
      return white_f_;  // in the margin, no square within reach
    // Inside one square by more than the footprint: one sample is exact.
    const double cu = x / t.square, cv = y / t.square;
    const double fu = cu - std::floor(cu), fv = cv - std::floor(cv);
    const double margin = reach / t.square;
    if (fu > margin && fu < 1 - margin && fv > margin && fv < 1 - margin) return target_point(x, y);
  }
  // On or near a square's edge (or a grazing view): supersample the print.
  Eigen::Vector3f sum = Eigen::Vector3f::Zero();
  for (int j = 0; j < kTargetSub; ++j) {
    for (int i = 0; i < kTargetSub; ++i) {
      const double u = col + (i + 0.5) / kTargetSub - 0.5, v = row + (j + 0.5) / kTargetSub - 0.5;
      double sx = 0, sy = 0;
      sum += target_plane(ray_at(u, v), sx, sy) ? target_point(sx, sy) : white_f_;
    }
  }
  return sum / static_cast<float>(kTargetSub * kTargetSub);
}

}  // namespace armlab::hil
