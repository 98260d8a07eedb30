// A planar checkerboard calibration target for the twin's camera (intrinsic calibration:
// host/vision/intrinsics.hpp): its geometry, its validation and a generator of varied,
// fully visible poses. CameraRenderer::render (camera.hpp) draws it.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "armlab/hil/camera_config.hpp"

namespace armlab::hil {

// (inner_cols + 1) x (inner_rows + 1) squares alternate black and white, the top-left one
// black (OpenCV's pattern), printed on a white plate with a white border of `margin` around
// the squares and `thickness` behind the print.
//
// Board frame, as OpenCV's object points have it: origin at the first inner corner, x along
// a row of inner corners, y down a column, z into the plate (away from a viewer who sees the
// board upright); inner corner (i, j) is at (i square, j square, 0) and the printed face is
// the plane z = 0, facing -z. Square (a, b), a in 0..inner_cols, b in 0..inner_rows, spans
// x in [(a - 1) square, a square], y in [(b - 1) square, b square]; black when a + b is even.
struct Checkerboard {
  int inner_cols = 9, inner_rows = 6;  // inner corners per row and per column, 2..64
  double square = 0.025;               // [m] edge of one square, 0.002..0.5
  double margin = 0.025;               // [m] white border around the squares, 0..1
  double thickness = 0.005;            // [m] the plate behind the print, 0.0001..0.1
  Eigen::Isometry3d world_from_board = Eigen::Isometry3d::Identity();

  // World points of the inner corners in OpenCV's order: row by row (j), along each row (i).
  [[nodiscard]] std::vector<Eigen::Vector3d> inner_corners() const;
};

// Throws ConfigError naming the field, its value and the range above.
void validate(const Checkerboard& target);

// `count` varied world_from_board poses of `target` (its own pose ignored) for `camera`, all
// of them fully visible: the board's centre 0.35..0.8 m deep, tilted up to 40 deg about the
// camera's x and y axes, its printed face seen at most 60 deg off the line of sight, the
// whole checker (the squares, not just the inner corners) inside the image by 8 px with the
// camera's distortion, and the plate above the world's board plane z = 0 and beyond the
// camera's minimum depth. View n is aimed at cell n mod 9 of a 3 x 3 grid over the image and
// slid sideways until it fits, so that corners reach the image's edges and corners, where
// distortion shows. In the corner cells the board is 0.6..0.8 m deep, tilted at most 30 deg
// and turned within 8 deg of square, so that its corner and small squares reach into the
// image's corner; elsewhere it turns anywhere in plane. A pure function of (camera, target,
// count, seed). Throws ConfigError on an invalid target, Error when no pose fits (the board
// too large for the image at these distances).
[[nodiscard]] std::vector<Eigen::Isometry3d> checkerboard_poses(const CameraConfig& camera,
                                                                const Checkerboard& target,
                                                                std::size_t count,
                                                                std::uint64_t seed);

}  // namespace armlab::hil
