// Intrinsic calibration of a camera from views of a planar checkerboard: the pattern's inner
// corners found in each image (cv::findChessboardCorners, refined by cv::cornerSubPix), then
// Zhang's method with Brown-Conrady distortion as cv::calibrateCamera solves it.
//
// Conventions
//   - Pixel coordinates as OpenCV has them: the centre of pixel (col, row) is at (col, row).
//   - The pattern is named by its inner corners (where four squares meet), per row x per
//     column, as OpenCV's patternSize and hil::Checkerboard have it: "9x6" is a board of
//     10 x 7 squares. Object points: inner corner (i, j) at (i square, j square, 0) [m].
//   - Distortion: Brown-Conrady, OpenCV's order k1, k2, p1, p2, k3 (Intrinsics).
//
// Taking the images: 15 or more views of the whole board, held at different distances and
// tilted up to about 40 degrees, with corners reaching the image's edges and corners (where
// the distortion is), the board flat and the image sharp. armlab-hil --render-checkerboards
// writes such a set from the twin.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "armlab/host/vision/frame_source.hpp"

namespace armlab::host::vision {

struct PatternSize {
  int cols = 9;  // inner corners per row, 2..64
  int rows = 6;  // inner corners per column, 2..64
};

// "COLSxROWS", e.g. "9x6". Throws ConfigError naming the text and the rule.
[[nodiscard]] PatternSize parse_pattern(const std::string& text);

// One image to calibrate from; `name` (the file's name) identifies it in results and errors.
struct CalibrationImage {
  std::string name;
  cv::Mat image;  // CV_8UC3 BGR, CV_8UC4 BGRA or CV_8UC1 grey
};

// Every *_colour.png in `dir` (a folder written by armlab-hil --record or
// --render-checkerboards), or, when there is none, every .png, .jpg and .jpeg, in name order.
// Throws ConfigError when `dir` is not a folder or holds no image, IoError naming a file that
// does not decode.
[[nodiscard]] std::vector<CalibrationImage> load_calibration_images(
    const std::filesystem::path& dir);

// The pattern's inner corners in `image`, in OpenCV's order (row by row), refined to
// sub-pixel; nullopt when the whole pattern is not found. cornerSubPix's window grows with the
// corners' spacing (about 0.45 of the nearest neighbour's distance, 3..11 px half width), so
// that it never reaches a neighbouring corner. Throws Error on an empty image or an
// unsupported type, ConfigError on an invalid pattern.
[[nodiscard]] std::optional<std::vector<cv::Point2f>> find_checkerboard(const cv::Mat& image,
                                                                        PatternSize pattern);

struct IntrinsicsOptions {
  std::size_t min_images = 5;  // views with the pattern found, at least 3 (the method's minimum)
  // k3 stays 0 unless freed: with a normal (not wide-angle) lens it is poorly determined and
  // trades off against k1 and k2, bending the model where no corner was seen.
  bool fix_k3 = true;
  bool zero_tangential = false;  // p1 = p2 = 0 (a lens centred on the sensor)
};

// One standard deviation of each estimated parameter (0 for a fixed one).
struct IntrinsicsSigma {
  double fx = 0, fy = 0, cx = 0, cy = 0;  // [px]
  std::array<double, 5> distortion{};     // k1, k2, p1, p2, k3
};

struct CalibrationView {
  std::string name;                  // CalibrationImage::name
  double rms = 0;                    // [px] reprojection error over this view's corners
  std::vector<cv::Point2f> corners;  // [px] detected, OpenCV's order
  Eigen::Isometry3d camera_from_board = Eigen::Isometry3d::Identity();  // board frame as above
};

struct IntrinsicsCalibration {
  Intrinsics intrinsics;
  IntrinsicsSigma sigma;
  double rms = 0;  // [px] reprojection error over every corner of every view used
  PatternSize pattern;
  double square = 0;                   // [m]
  std::vector<CalibrationView> views;  // the images with the pattern found, input order
  std::vector<std::string> not_found;  // names of the images without it, input order
};

// Calibrates from the images in which the whole pattern is found. `square` [m] is the edge
// of one square (0 < square <= 1). Throws ConfigError on an invalid pattern, square or
// min_images; Error naming the images when they are empty, of an unsupported type or of
// differing sizes, and when fewer than options.min_images show the pattern (naming those
// that do not).
[[nodiscard]] IntrinsicsCalibration calibrate_intrinsics(
    const std::vector<CalibrationImage>& images, PatternSize pattern, double square,
    const IntrinsicsOptions& options = {});

// YAML: intrinsics: {width, height, fx, fy, cx, cy, distortion [k1, k2, p1, p2, k3]} (the same
// map as save_calibration's calibration.intrinsics), and intrinsic_calibration:
// {reprojection_rms_px, pattern [cols, rows], square_m, sigma {fx, fy, cx, cy, distortion},
// views [{image, rms_px}], not_found [names]}. save throws IoError naming the file.
void save_intrinsics(const std::filesystem::path& path, const IntrinsicsCalibration& calibration);
// Reads the intrinsics map of a file from save_intrinsics, or calibration.intrinsics of one
// from save_calibration. Throws ConfigError naming the file and the field.
[[nodiscard]] Intrinsics load_intrinsics(const std::filesystem::path& path);
// The same from the file's text; `source_name` names it in errors.
[[nodiscard]] Intrinsics parse_intrinsics_file(const std::string& yaml_text,
                                               const std::string& source_name);

}  // namespace armlab::host::vision
