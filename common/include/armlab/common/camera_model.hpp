// The camera model every program shares: pinhole intrinsics with Brown-Conrady distortion
// (OpenCV's model and coefficient order), projection and back-projection, and the pose
// convention. The twin's renderer draws with it, the host's vision calibrates and measures
// with it, and the camera stream carries it (proto/camera.proto).
//
// Conventions
//   - Camera frame as OpenCV has it: x right, y down, z forward along the optical axis.
//     A camera's pose is world_from_camera: it maps camera coordinates to world coordinates.
//   - Pixel coordinates as OpenCV has them: the centre of pixel (col, row) is at (col, row).
//   - Normalised image coordinates (x, y) = (X / Z, Y / Z) of a camera-frame point, before
//     distortion; depth is the z-depth Z along the optical axis (as a RealSense reports it).
//   - Distortion (k1, k2, p1, p2, k3): with r2 = x^2 + y^2,
//       xd = x (1 + k1 r2 + k2 r2^2 + k3 r2^3) + 2 p1 x y + p2 (r2 + 2 x^2)
//       yd = y (1 + k1 r2 + k2 r2^2 + k3 r2^3) + p1 (r2 + 2 y^2) + 2 p2 x y
//     and the pixel is (fx xd + cx, fy yd + cy).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>

namespace armlab::camera {

struct Intrinsics {
  int width = 0, height = 0;  // [px]
  double fx = 0, fy = 0;      // [px]
  double cx = 0, cy = 0;      // [px] principal point, pixel centres at integers
  // Brown-Conrady, OpenCV's order and model: k1, k2, p1, p2, k3. All zero = pinhole.
  std::array<double, 5> distortion{};

  [[nodiscard]] bool distorted() const noexcept {
    for (const double d : distortion) {
      if (d != 0.0) return true;
    }
    return false;
  }
  friend bool operator==(const Intrinsics&, const Intrinsics&) = default;
};

// The colour stream's factory intrinsics of the board's RGB-D camera at 1280 x 720.
[[nodiscard]] Intrinsics factory_intrinsics() noexcept;

// The largest image side, in pixels, that any frame or camera file may have.
inline constexpr int kMaxImageSide = 16384;

// Throws ConfigError naming `where`, the field and the value: sizes 1..kMaxImageSide, focal lengths
// > 0, the principal point inside the image, distortion coefficients finite.
void validate(const Intrinsics& intrinsics, const std::string& where);

// Pixel of the normalised image point (x, y), distorted.
[[nodiscard]] Eigen::Vector2d to_pixel(const Intrinsics& k, double x, double y) noexcept;
// Normalised undistorted image coordinates of pixel (u, v): the distortion inverted by the
// fixed-point iteration cv::undistortPoints uses (30 rounds; exact for a pinhole).
[[nodiscard]] Eigen::Vector2d to_normalised(const Intrinsics& k, double u, double v) noexcept;

// Pixel of a camera-frame point, nullopt when it is not in front of the camera (Z <= 1 nm).
[[nodiscard]] std::optional<Eigen::Vector2d> project(const Intrinsics& k,
                                                     const Eigen::Vector3d& camera_point) noexcept;
// Camera-frame point seen at pixel (u, v) with z-depth `depth` [m].
[[nodiscard]] Eigen::Vector3d back_project(const Intrinsics& k, const Eigen::Vector2d& pixel,
                                           double depth) noexcept;

// world_from_camera of a camera at `position` whose optical axis (+z) passes through
// `look_at`, with the image's top (-y) toward `up` as far as the axis allows, then rotated
// by `roll` [rad] about its own +z (right-handed). Throws ConfigError when the axis is
// parallel to `up` or position == look_at.
[[nodiscard]] Eigen::Isometry3d look_at_pose(const Eigen::Vector3d& position,
                                             const Eigen::Vector3d& look_at, double roll,
                                             const Eigen::Vector3d& up = Eigen::Vector3d::UnitY());

}  // namespace armlab::camera
