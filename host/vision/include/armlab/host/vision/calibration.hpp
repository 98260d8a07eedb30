// Extrinsic calibration of the overhead RGB-D camera from the board's AprilTags, and the
// conversions built on it.
//
// Conventions
//   - World frame: origin at the arm's base, +x right, +y away from the arm over the board,
//     +z up, metres; the board's top surface is z = 0 (armlab/common/workspace.hpp,
//     config/board.yaml).
//   - Camera frame as OpenCV has it: x right, y down, z forward along the optical axis.
//     world_from_camera maps camera coordinates to world coordinates.
//   - Pixel coordinates as OpenCV has them: the centre of pixel (col, row) is at (col, row).
//     libapriltag reports corners with pixel centres at +0.5; TagDetection holds them
//     converted to OpenCV's convention.
//   - Depth: z-depth along the optical axis [m] (a depth image's mm / 1000).
//   - Tag corners in libapriltag's order: p[0..3] = the tag's (-h, -h), (h, -h), (h, h),
//     (-h, h) in its own frame (x along its yaw, y 90 deg left of it), h = tag_size / 2.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "armlab/common/workspace.hpp"
#include "armlab/host/vision/frame_source.hpp"

namespace armlab::host::vision {

struct TagDetection {
  int id = 0;
  std::array<cv::Point2d, 4> corners;  // [px] OpenCV's convention, libapriltag's order
  cv::Point2d centre;                  // [px]
  double decision_margin = 0;          // libapriltag's quality figure
  int hamming = 0;                     // corrected bits
};

struct TagDetectorOptions {
  int threads = 1;
  // libapriltag's quad_decimate: quads are found on an image decimated by this factor, then
  // the edges are refined on the full-resolution image (refine_edges stays on). 1 = full
  // resolution; 2 is about 3x faster at a corner cost measured in bench/vision_bench.
  float quad_decimate = 1.0F;
};

// libapriltag's detector for tagStandard41h12 at full resolution (quad_decimate 1) unless
// told otherwise, edges refined, single-threaded by default, correcting up to 1 bit.
// Building it costs a few hundred milliseconds (the family's decode table): make one and
// reuse it across frames. Not thread-safe.
class TagDetector {
 public:
  explicit TagDetector(int threads = 1);
  explicit TagDetector(const TagDetectorOptions& options);
  ~TagDetector();
  TagDetector(const TagDetector&) = delete;
  TagDetector& operator=(const TagDetector&) = delete;

  // `image`: CV_8UC3 BGR or CV_8UC1 grey. Detections with hamming > max_hamming are dropped.
  // Sorted by id.
  [[nodiscard]] std::vector<TagDetection> detect(const cv::Mat& image, int max_hamming = 1) const;

  // The same within `regions` of `image` only, in full-image coordinates: each region is
  // clipped to the image, its origin moved down to libapriltag's threshold tiles (4 px times
  // quad_decimate) so that the crop sees the same tiles as the whole frame, and overlapping
  // regions are merged (a tag is reported once). A tag lying wholly inside a region with
  // its threshold tiles is found as the full-frame detection finds it. Throws armlab::Error
  // for an image of another type.
  [[nodiscard]] std::vector<TagDetection> detect_in(const cv::Mat& image,
                                                    const std::vector<cv::Rect>& regions,
                                                    int max_hamming = 1) const;

  [[nodiscard]] const TagDetectorOptions& options() const noexcept { return options_; }

 private:
  struct Impl;
  TagDetectorOptions options_;
  std::unique_ptr<Impl> impl_;
};

struct Calibration {
  Intrinsics intrinsics;
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  double reprojection_rms = 0;  // [px] over all corners used
  std::vector<int> tags_used;   // board tag ids, ascending

  // Pixel of a world point [m] (with distortion); nullopt behind the camera.
  [[nodiscard]] std::optional<cv::Point2d> world_to_pixel(const Eigen::Vector3d& world) const;
  // World point of pixel (u, v) at z-depth `depth` [m].
  [[nodiscard]] Eigen::Vector3d pixel_to_world(const cv::Point2d& pixel, double depth) const;
  // Where the ray through pixel (u, v) meets the plane z = `plane_z` [m]; nullopt if it does not.
  [[nodiscard]] std::optional<Eigen::Vector3d> pixel_to_plane(const cv::Point2d& pixel,
                                                              double plane_z = 0) const;
  // The ray through a pixel: normalised undistorted image coordinates (x, y, 1), camera frame.
  [[nodiscard]] Eigen::Vector3d pixel_ray(const cv::Point2d& pixel) const;
};

struct CalibrationOptions {
  // Tags that must be visible: empty = every tag of the board.
  std::vector<int> required_tags;
  // Least number of board tags to solve with (when required_tags is empty, all are required).
  std::size_t min_tags = 4;
};

// Solves world_from_camera from detected tags: solvePnP (IPPE on the planar corners, then
// Levenberg-Marquardt refinement) over the four corners of every detected board tag.
// Throws armlab::Error naming the board tag ids that are missing when a required tag or too
// few tags are seen.
[[nodiscard]] Calibration calibrate_extrinsics(const std::vector<TagDetection>& detections,
                                               const workspace::Board& board,
                                               const Intrinsics& intrinsics,
                                               const CalibrationOptions& options = {});
// Detects the tags in `colour` with `detector` and calibrates.
[[nodiscard]] Calibration calibrate_extrinsics(const TagDetector& detector, const cv::Mat& colour,
                                               const workspace::Board& board,
                                               const Intrinsics& intrinsics,
                                               const CalibrationOptions& options = {});
// The same with a detector made for the call (slower: see TagDetector).
[[nodiscard]] Calibration calibrate_extrinsics(const cv::Mat& colour, const workspace::Board& board,
                                               const Intrinsics& intrinsics,
                                               const CalibrationOptions& options = {});

// ---- tags where the calibration expects them (the drift check) ----------------------------

// The search window around each board tag's projected square.
struct TagSearch {
  double scale = 2.0;  // window side over the projected square's larger extent
  int margin_px = 20;  // [px] added on each side
};

// One window per board tag (board order) whose four corners project in front of the camera:
// a square of scale x the projected square's larger extent + 2 margin_px, centred on the
// projected corners' box, clipped to `image`; tags whose window misses the image are left
// out. Throws armlab::Error for a scale below 1 or a negative margin.
[[nodiscard]] std::vector<cv::Rect> expected_tag_regions(const Calibration& calibration,
                                                         const workspace::Board& board,
                                                         cv::Size image,
                                                         const TagSearch& search = {});

// The board's tags detected only where `calibration` expects them (expected_tag_regions then
// TagDetector::detect_in): what a full-frame detection reports for those tags while the
// camera has not moved by more than the margin, in a small share of the time.
[[nodiscard]] std::vector<TagDetection> detect_expected_tags(
    const TagDetector& detector, const cv::Mat& image, const Calibration& calibration,
    const workspace::Board& board, const TagSearch& search = {}, int max_hamming = 1);

// Median z-depth [m] of the valid (non-zero) depth pixels within `radius` px of `pixel`
// (CV_16UC1 millimetres); nullopt when none is valid. Median over a window tames the
// sensor's per-pixel noise and dropouts.
[[nodiscard]] std::optional<double> sample_depth(const cv::Mat& depth_mm, const cv::Point2d& pixel,
                                                 int radius = 2);

// YAML: calibration: {intrinsics: {width, height, fx, fy, cx, cy, distortion[5]},
// world_from_camera: 16 numbers row-major, reprojection_rms_px, tags_used: [ids]}.
// save throws IoError naming the file; load throws ConfigError naming the file and field.
void save_calibration(const std::filesystem::path& path, const Calibration& calibration);
[[nodiscard]] Calibration load_calibration(const std::filesystem::path& path);
// The same from the file's text; `source_name` names it in errors.
[[nodiscard]] Calibration parse_calibration(const std::string& yaml_text,
                                            const std::string& source_name);

// A bird's-eye view of the board: image x along world +x, image y along world -y (far side of
// the board at the top), `px_per_mm` pixels per millimetre, covering the board's extent.
struct BirdsEye {
  cv::Matx33d homography;  // camera pixel -> bird's-eye pixel (plane z = 0)
  cv::Size size;           // [px] of the bird's-eye image
  double px_per_mm = 1;
  double x_min = 0, y_max = 0;  // [m] world point at bird's-eye pixel (-0.5, -0.5)

  // World point (z = 0) of a bird's-eye pixel, and back.
  [[nodiscard]] Eigen::Vector2d to_world(const cv::Point2d& pixel) const;
  [[nodiscard]] cv::Point2d to_pixel(const Eigen::Vector2d& world) const;
};

// Throws armlab::Error when px_per_mm is not in (0, 20] or the board is not in front of the
// camera. Lens distortion is ignored by the homography (warp an undistorted image if needed).
[[nodiscard]] BirdsEye birdseye(const Calibration& calibration, const workspace::Board& board,
                                double px_per_mm);
[[nodiscard]] cv::Mat warp_birdseye(const cv::Mat& colour, const BirdsEye& view);

}  // namespace armlab::host::vision
