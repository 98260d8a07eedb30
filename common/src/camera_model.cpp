#include "armlab/common/camera_model.hpp"

#include <cmath>
#include <sstream>

#include "armlab/common/error.hpp"

namespace armlab::camera {

Intrinsics factory_intrinsics() noexcept {
  Intrinsics k;
  k.width = 1280, k.height = 720;
  k.fx = 904.571, k.fy = 905.295;
  k.cx = 635.981, k.cy = 353.06;
  return k;
}

void validate(const Intrinsics& k, const std::string& where) {
  const auto fail = [&](const std::string& field, double value, const std::string& rule) {
    std::ostringstream s;
    s << where << "." << field << ": " << value << " " << rule;
    throw ConfigError(s.str());
  };
  const auto side = [&](const std::string& field, int value) {
    if (value < 1 || value > kMaxImageSide)
      fail(field, value, "is not 1.." + std::to_string(kMaxImageSide) + " px");
  };
  side("width", k.width);
  side("height", k.height);
  if (!(k.fx > 0) || !std::isfinite(k.fx)) fail("fx", k.fx, "is not a focal length > 0 px");
  if (!(k.fy > 0) || !std::isfinite(k.fy)) fail("fy", k.fy, "is not a focal length > 0 px");
  if (!(k.cx >= 0 && k.cx <= k.width)) fail("cx", k.cx, "is not inside the image's width");
  if (!(k.cy >= 0 && k.cy <= k.height)) fail("cy", k.cy, "is not inside the image's height");
  for (std::size_t i = 0; i < k.distortion.size(); ++i) {
    if (!std::isfinite(k.distortion[i]))
      fail("distortion[" + std::to_string(i) + "]", k.distortion[i], "is not a finite number");
  }
}

Eigen::Vector2d to_pixel(const Intrinsics& k, double x, double y) noexcept {
  if (k.distorted()) {
    const auto& d = k.distortion;
    const double r2 = x * x + y * y;
    const double radial = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
    const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
    const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
    x = xd, y = yd;
  }
  return {k.fx * x + k.cx, k.fy * y + k.cy};
}

Eigen::Vector2d to_normalised(const Intrinsics& k, double u, double v) noexcept {
  const double xd = (u - k.cx) / k.fx, yd = (v - k.cy) / k.fy;
  if (!k.distorted()) return {xd, yd};
  const auto& d = k.distortion;
  double x = xd, y = yd;
  for (int it = 0; it < 30; ++it) {
    const double r2 = x * x + y * y;
    const double radial = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
    const double dx = 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
    const double dy = d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
    x = (xd - dx) / radial;
    y = (yd - dy) / radial;
  }
  return {x, y};
}

std::optional<Eigen::Vector2d> project(const Intrinsics& k, const Eigen::Vector3d& p) noexcept {
  if (p.z() <= 1e-9) return std::nullopt;
  return to_pixel(k, p.x() / p.z(), p.y() / p.z());
}

Eigen::Vector3d back_project(const Intrinsics& k, const Eigen::Vector2d& pixel,
                             double depth) noexcept {
  const Eigen::Vector2d n = to_normalised(k, pixel.x(), pixel.y());
  return {n.x() * depth, n.y() * depth, depth};
}

Eigen::Isometry3d look_at_pose(const Eigen::Vector3d& position, const Eigen::Vector3d& look_at,
                               double roll, const Eigen::Vector3d& up) {
  const Eigen::Vector3d axis = look_at - position;
  if (axis.norm() < 1e-9) throw ConfigError("camera pose: look_at equals position");
  const Eigen::Vector3d z = axis.normalized();
  const Eigen::Vector3d x_raw = z.cross(up);
  if (x_raw.norm() < 1e-9) throw ConfigError("camera pose: the optical axis is parallel to up");
  const Eigen::Vector3d x = x_raw.normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.col(0) = x, r.col(1) = y, r.col(2) = z;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = position;
  return t;
}

}  // namespace armlab::camera
