// The camera renderer's board: the mat, its grid lines, edges and base plate with box-filtered
// coverage, and the AprilTags' bitmaps, evaluated once per pixel into the board's view.
#include <algorithm>
#include <cmath>
#include <limits>

#include "armlab/hil/camera.hpp"
#include "camera_detail.hpp"

namespace armlab::hil {

using detail::coverage;
using detail::kSub;
using detail::nearest;

Eigen::Vector3f CameraRenderer::board_colour(double x, double y, double hx,
                                             double hy) const noexcept {
  const Board& b = board_;
  const double on_board = coverage(x, hx, b.x_min, b.x_max) * coverage(y, hy, b.y_min, b.y_max);
  if (on_board <= 0) return table_f_;
  const double half_line = b.grid_line_width / 2;
  const double inv_grid = 1.0 / b.grid;
  const double gx = nearest(x * inv_grid) * b.grid, gy = nearest(y * inv_grid) * b.grid;
  const double cx = coverage(x, hx, gx - half_line, gx + half_line);
  const double cy = coverage(y, hy, gy - half_line, gy + half_line);
  const double grid = cx + cy - cx * cy;
  const double plate =
      coverage(x, hx, b.base_x_min, b.base_x_max) * coverage(y, hy, b.base_y_min, b.base_y_max);
  Eigen::Vector3f surface = surface_f_;
  if (grid > 0) surface += static_cast<float>(grid) * (grid_f_ - surface);
  if (plate > 0) surface += static_cast<float>(plate) * (plate_f_ - surface);
  if (on_board >= 1) return surface;
  return static_cast<float>(on_board) * surface + static_cast<float>(1 - on_board) * table_f_;
}

Eigen::Vector3f CameraRenderer::board_point(double x, double y) const noexcept {
  for (const Tag& t : tags_) {
    const double dx = x - t.centre.x(), dy = y - t.centre.y();
    const double lx = t.cos_yaw * dx + t.sin_yaw * dy, ly = -t.sin_yaw * dx + t.cos_yaw * dy;
    if (std::abs(lx) >= t.paper_half || std::abs(ly) >= t.paper_half) continue;
    // Cells -1 and 9 are the paper margin; the arguments stay positive, so casts floor.
    const int col = static_cast<int>(lx / t.cell + 5.5) - 1;
    const int row = static_cast<int>(-ly / t.cell + 5.5) - 1;
    if (col < 0 || col > 8 || row < 0 || row > 8) return white_f_;
    return t.white[static_cast<std::size_t>(row * 9 + col)] != 0 ? white_f_ : black_f_;
  }
  constexpr double kPoint = 1e-7;  // [m] a point sample's half width
  return board_colour(x, y, kPoint, kPoint);
}

Eigen::Vector3f CameraRenderer::board_pixel(int col, int row, double xn, double yn,
                                            float& depth) const noexcept {
  const Eigen::Matrix3d& r = world_rot_cam_;
  const double dx = r(0, 0) * xn + r(0, 1) * yn + r(0, 2);
  const double dy = r(1, 0) * xn + r(1, 1) * yn + r(1, 2);
  const double dz = r(2, 0) * xn + r(2, 1) * yn + r(2, 2);
  if (dz >= -1e-12) {
    depth = std::numeric_limits<float>::infinity();
    return table_f_;
  }
  const double inv_dz = 1.0 / dz;
  const double t = -centre_.z() * inv_dz;
  depth = static_cast<float>(t);
  const double x = centre_.x() + t * dx, y = centre_.y() + t * dy;
  // The pixel's footprint on the plane: dP/du = t / fx (r0 - (r0.z / d.z) d), likewise v.
  const double su = t * inv_fx_, sv = t * inv_fy_;
  const double kx = r(2, 0) * inv_dz, ky = r(2, 1) * inv_dz;
  const double dux = su * (r(0, 0) - kx * dx), duy = su * (r(1, 0) - kx * dy);
  const double dvx = sv * (r(0, 1) - ky * dx), dvy = sv * (r(1, 1) - ky * dy);
  const double hx = 0.5 * (std::abs(dux) + std::abs(dvx)) + 1e-9;
  const double hy = 0.5 * (std::abs(duy) + std::abs(dvy)) + 1e-9;
  for (const Tag& tag : tags_) {
    if (col < tag.x0 || col > tag.x1 || row < tag.y0 || row > tag.y1) continue;
    const double ox = x - tag.centre.x(), oy = y - tag.centre.y();
    const double lx = tag.cos_yaw * ox + tag.sin_yaw * oy;
    const double ly = -tag.sin_yaw * ox + tag.cos_yaw * oy;
    const double reach = std::hypot(hx, hy) * 1.5;  // [m] beyond the footprint, rotated
    if (std::abs(lx) >= tag.paper_half + reach || std::abs(ly) >= tag.paper_half + reach) continue;
    // Inside one cell by more than the footprint: one sample is exact.
    const double cu = lx / tag.cell + 5.5, cv = -ly / tag.cell + 5.5;
    const double margin = reach / tag.cell;
    const double fu = cu - std::floor(cu), fv = cv - std::floor(cv);
    if (std::abs(lx) < tag.paper_half - reach && std::abs(ly) < tag.paper_half - reach &&
        fu > margin && fu < 1 - margin && fv > margin && fv < 1 - margin) {
      return board_point(x, y);
    }
    // On or near a cell edge: supersample the bitmap.
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    for (int j = 0; j < kSub; ++j) {
      for (int i = 0; i < kSub; ++i) {
        const double u = col + (i + 0.5) / kSub - 0.5, v = row + (j + 0.5) / kSub - 0.5;
        const Eigen::Vector2d rs = ray_at(u, v);
        const double sx = r(0, 0) * rs.x() + r(0, 1) * rs.y() + r(0, 2);
        const double sy = r(1, 0) * rs.x() + r(1, 1) * rs.y() + r(1, 2);
        const double sz = r(2, 0) * rs.x() + r(2, 1) * rs.y() + r(2, 2);
        const double ts = -centre_.z() / sz;
        sum += board_point(centre_.x() + ts * sx, centre_.y() + ts * sy);
      }
    }
    return sum / static_cast<float>(kSub * kSub);
  }
  return board_colour(x, y, hx, hy);
}

void CameraRenderer::build_board_view() {
  const int w = config_.intrinsics.width, h = config_.intrinsics.height;
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  board_view_.resize(n);
  board_depth_.resize(n);
  for (int row = 0; row < h; ++row) {
    for (int col = 0; col < w; ++col) {
      const std::size_t i = static_cast<std::size_t>(row) * static_cast<std::size_t>(w) +
                            static_cast<std::size_t>(col);
      const Eigen::Vector2d r = pixel_ray(col, row);
      board_view_[i] = board_pixel(col, row, r.x(), r.y(), board_depth_[i]);
    }
  }
}

}  // namespace armlab::hil
