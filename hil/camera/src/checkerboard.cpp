// The checkerboard calibration target: its corners, its validation and the generator of its
// poses (checkerboard.hpp).
#include "armlab/hil/checkerboard.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <string>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/error.hpp"
#include "camera_noise.hpp"

namespace armlab::hil {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNear = 0.35, kFar = 0.8;          // [m] z-depth of the board's centre
constexpr double kMaxTilt = 40.0 * kPi / 180.0;     // [rad] about the camera's x and y
constexpr double kMaxOblique = 60.0 * kPi / 180.0;  // [rad] print normal vs line of sight
// Corner cells: [m] nearest depth, [rad] tilt about x and y, turn off square.
constexpr double kCornerNear = 0.6, kCornerTilt = 30.0 * kPi / 180.0;
constexpr double kMaxCornerSpin = 8.0 * kPi / 180.0;
constexpr double kEdge = 8.0;              // [px] checker to the image border
constexpr double kAbovePlane = 0.005;      // [m] plate above the world's z = 0
constexpr std::uint64_t kAttempts = 1000;  // draws per pose before giving up

// What every pose of one target is checked against, in the board frame.
struct TargetShape {
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;  // [m] the squares' extent
  // The checker's outline, sampled along its edges: under distortion an edge's extreme
  // pixel need not be at a corner.
  std::vector<Eigen::Vector3d> outline;
  std::array<Eigen::Vector3d, 8> plate;  // the plate's corners
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
};

TargetShape target_shape(const Checkerboard& target) {
  TargetShape t;
  const double s = target.square;
  t.x0 = -s, t.x1 = target.inner_cols * s, t.y0 = -s, t.y1 = target.inner_rows * s;
  constexpr int kPerEdge = 8;
  for (int i = 0; i < kPerEdge; ++i) {
    const double f = static_cast<double>(i) / kPerEdge;
    t.outline.emplace_back(t.x0 + f * (t.x1 - t.x0), t.y0, 0.0);
    t.outline.emplace_back(t.x1, t.y0 + f * (t.y1 - t.y0), 0.0);
    t.outline.emplace_back(t.x1 - f * (t.x1 - t.x0), t.y1, 0.0);
    t.outline.emplace_back(t.x0, t.y1 - f * (t.y1 - t.y0), 0.0);
  }
  for (std::size_t i = 0; i < 8; ++i) {
    t.plate[i] = {(i & 1) ? t.x1 + target.margin : t.x0 - target.margin,
                  (i & 2) ? t.y1 + target.margin : t.y0 - target.margin,
                  (i & 4) ? target.thickness : 0.0};
  }
  t.centre = {(t.x0 + t.x1) / 2, (t.y0 + t.y1) / 2, 0.0};
  return t;
}

// One drawn view before it is fitted into the image: depth, orientation, the pixel its
// centre is aimed at.
struct View {
  double depth = 0;  // [m]
  Eigen::Matrix3d rot = Eigen::Matrix3d::Identity();
  double u = 0, v = 0;  // [px]
};

View draw_view(const Intrinsics& k, int cell, std::uint64_t seed, std::uint64_t stream) {
  const auto draw = [&](std::uint64_t j) { return unit_draw(seed, stream, j); };
  // In a corner cell the board is far, little tilted and turned within a few degrees of a
  // multiple of 90 deg, so that its own corner (not a side of it) and small squares go into
  // the image's corner, where the distortion is largest; elsewhere it turns anywhere.
  const bool corner_cell = cell != 1 && cell != 3 && cell != 4 && cell != 5 && cell != 7;
  const double closest = corner_cell ? kCornerNear : kNear;
  View view;
  view.depth = closest + (kFar - closest) * draw(0);
  const double tilt = corner_cell ? kCornerTilt : kMaxTilt;
  const double spin = corner_cell
                          ? std::floor(4 * draw(3)) * kPi / 2 + (2 * draw(6) - 1) * kMaxCornerSpin
                          : (2 * draw(3) - 1) * kPi;
  view.rot = (Eigen::AngleAxisd((2 * draw(1) - 1) * tilt, Eigen::Vector3d::UnitX()) *
              Eigen::AngleAxisd((2 * draw(2) - 1) * tilt, Eigen::Vector3d::UnitY()) *
              Eigen::AngleAxisd(spin, Eigen::Vector3d::UnitZ()))
                 .toRotationMatrix();
  // Aim the centre at the cell's outer border (the image's corner in a corner cell, a random
  // point of the image's edge in an edge cell, anywhere in the middle cell; pinhole).
  const auto aim = [&](int index, double size, double r) {
    return index == 1 ? size * (1 + r) / 3 - 0.5 : (index == 0 ? -0.5 : size - 0.5);
  };
  view.u = aim(cell % 3, k.width, draw(4));
  view.v = aim(cell / 3, k.height, draw(5));
  return view;
}

// Slides the board's centre `centre_c` (camera frame) sideways at constant depth until its
// distorted outline is inside the image by kEdge: it ends up against the image's edges.
// False when the outline does not fit or goes behind the camera.
bool slide_into_image(const Intrinsics& k, const TargetShape& shape, const View& view,
                      Eigen::Vector3d& centre_c) {
  const double umin = kEdge, umax = k.width - 1 - kEdge;
  const double vmin = kEdge, vmax = k.height - 1 - kEdge;
  for (int push = 0; push < 30; ++push) {
    double lo_u = kInf, hi_u = -kInf, lo_v = kInf, hi_v = -kInf;
    for (const Eigen::Vector3d& q : shape.outline) {
      const Eigen::Vector3d pc = view.rot * (q - shape.centre) + centre_c;
      if (pc.z() < 0.05) return false;
      const Eigen::Vector2d px = camera::to_pixel(k, pc.x() / pc.z(), pc.y() / pc.z());
      lo_u = std::min(lo_u, px.x()), hi_u = std::max(hi_u, px.x());
      lo_v = std::min(lo_v, px.y()), hi_v = std::max(hi_v, px.y());
    }
    if (hi_u - lo_u > umax - umin || hi_v - lo_v > vmax - vmin) return false;
    const double du = lo_u < umin ? umin - lo_u : (hi_u > umax ? umax - hi_u : 0.0);
    const double dv = lo_v < vmin ? vmin - lo_v : (hi_v > vmax ? vmax - hi_v : 0.0);
    if (du == 0 && dv == 0) return true;
    // 10 % beyond the overflow: converges whether distortion magnifies or shrinks there.
    centre_c.x() += 1.1 * du / k.fx * view.depth;
    centre_c.y() += 1.1 * dv / k.fy * view.depth;
  }
  return false;
}

// world_from_board of view `n`, attempt `attempt`, when it passes every rule.
std::optional<Eigen::Isometry3d> try_pose(const CameraConfig& camera, const TargetShape& shape,
                                          std::size_t n, std::uint64_t attempt,
                                          std::uint64_t seed) {
  const Intrinsics& k = camera.intrinsics;
  const std::uint64_t stream = static_cast<std::uint64_t>(n) * kAttempts + attempt;
  const View view = draw_view(k, static_cast<int>(n % 9), seed, stream);
  Eigen::Vector3d centre_c((view.u - k.cx) / k.fx * view.depth, (view.v - k.cy) / k.fy * view.depth,
                           view.depth);
  if (!slide_into_image(k, shape, view, centre_c)) return std::nullopt;
  // The plate's z points into it: along the line of sight when the print faces the camera.
  if (view.rot.col(2).dot(centre_c.normalized()) < std::cos(kMaxOblique)) return std::nullopt;
  Eigen::Isometry3d camera_from_board = Eigen::Isometry3d::Identity();
  camera_from_board.linear() = view.rot;
  camera_from_board.translation() = centre_c - view.rot * shape.centre;
  const Eigen::Isometry3d world_from_board = camera.world_from_camera * camera_from_board;
  const bool clear =
      std::all_of(shape.plate.begin(), shape.plate.end(), [&](const Eigen::Vector3d& q) {
        return (world_from_board * q).z() > kAbovePlane &&
               (camera_from_board * q).z() > camera.depth_min;
      });
  if (!clear) return std::nullopt;
  return world_from_board;
}

}  // namespace

std::vector<Eigen::Vector3d> Checkerboard::inner_corners() const {
  std::vector<Eigen::Vector3d> out;
  out.reserve(static_cast<std::size_t>(std::max(0, inner_cols * inner_rows)));
  for (int j = 0; j < inner_rows; ++j) {
    for (int i = 0; i < inner_cols; ++i)
      out.push_back(world_from_board * Eigen::Vector3d(i * square, j * square, 0.0));
  }
  return out;
}

void validate(const Checkerboard& t) {
  const auto fail = [](const std::string& field, double value, const std::string& rule) {
    std::ostringstream s;
    s << "checkerboard: " << field << " " << value << " " << rule;
    throw ConfigError(s.str());
  };
  if (t.inner_cols < 2 || t.inner_cols > 64) fail("inner_cols", t.inner_cols, "is outside 2..64");
  if (t.inner_rows < 2 || t.inner_rows > 64) fail("inner_rows", t.inner_rows, "is outside 2..64");
  if (!(t.square >= 0.002 && t.square <= 0.5)) fail("square", t.square, "m is outside 0.002..0.5");
  if (!(t.margin >= 0 && t.margin <= 1)) fail("margin", t.margin, "m is outside 0..1");
  if (!(t.thickness >= 0.0001 && t.thickness <= 0.1))
    fail("thickness", t.thickness, "m is outside 0.0001..0.1");
  const Eigen::Matrix3d r = t.world_from_board.linear();
  const double ortho = (r.transpose() * r - Eigen::Matrix3d::Identity()).norm();
  if (!(ortho <= 1e-6) || !(r.determinant() > 0))
    fail("world_from_board: |R^T R - I| =", ortho, "(a proper rotation needs <= 1e-6, det > 0)");
}

std::vector<Eigen::Isometry3d> checkerboard_poses(const CameraConfig& camera,
                                                  const Checkerboard& target, std::size_t count,
                                                  std::uint64_t seed) {
  validate(target);
  const TargetShape shape = target_shape(target);
  std::vector<Eigen::Isometry3d> out;
  out.reserve(count);
  for (std::size_t n = 0; n < count; ++n) {
    std::optional<Eigen::Isometry3d> pose;
    for (std::uint64_t attempt = 0; attempt < kAttempts && !pose; ++attempt)
      pose = try_pose(camera, shape, n, attempt, seed);
    if (!pose) {
      std::ostringstream m;
      m << "checkerboard poses: no pose of a " << shape.x1 - shape.x0 << " x "
        << shape.y1 - shape.y0 << " m checker fits the " << camera.intrinsics.width << "x"
        << camera.intrinsics.height << " image at " << kNear << ".." << kFar << " m (view " << n
        << ", " << kAttempts << " draws)";
      throw Error(m.str());
    }
    out.push_back(*pose);
  }
  return out;
}

}  // namespace armlab::hil
