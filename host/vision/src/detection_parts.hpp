// The block detector's internals, shared by its translation units (see detection.hpp for the
// method): the per-frame maps, a face's outline, the side fit and the per-face steps.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "armlab/host/vision/detection.hpp"

namespace armlab::host::vision::detail {

inline constexpr double kPi = 3.14159265358979323846;

// A square's (or rectangle's) four sides fitted to outline points on the top's plane:
// the sides' lines u = offset[0], v = offset[1], u = offset[2], v = offset[3] in the frame
// at `centre` rotated by `theta` (u along theta, v 90 degrees left of it).
struct SideFit {
  double theta = 0;                // [rad]
  cv::Point2d centre;              // [mm] world x, y
  std::array<double, 4> offset{};  // [mm]
  std::array<int, 4> inliers{};    // points on each side that the lines were fitted to
  std::array<double, 4> span{};    // [mm] extent of those points along their side
  double rms = 0;                  // [mm] residual of the side points, corners and gate aside
  double inlier_share = 0;         // of the visible non-corner points, those within the gate
};

// Starting from the min-area rectangle, assigns each visible point to its nearest side
// (corners left out: the inner 75 % of each side), and solves one shared orientation and
// four offsets by least squares (two pairs of parallel lines at right angles), iterated with
// a residual gate of 3 sigma so that stray points (an anti-aliased corner, a neighbour's
// edge) do not tilt the sides. Occluded points (flag 1) bound the region but are not fitted.
[[nodiscard]] SideFit fit_sides(const std::vector<cv::Point2f>& pts,
                                const std::vector<std::uint8_t>& occluded,
                                const cv::RotatedRect& rect);

inline constexpr double kSmallArea =
    workspace::kSmallBlock * workspace::kSmallBlock * 1e6;  // [mm^2]

// Frame-wide inputs of the per-face measurement.
struct FrameMaps {
  const cv::Mat& height;      // CV_32FC1 [m] world z of paint pixels, -1 elsewhere
  const cv::Mat& arm_mask;    // CV_8UC1, non-zero on the arm
  const cv::Mat& balanced;    // CV_8UC3 the white-balanced colour frame
  const cv::Mat& near_depth;  // CV_16UC1 [mm] nearest depth in each 3 x 3, 65535 = none
  const Calibration& calibration;
  const DetectorOptions& options;
};

// A top face's outline, projected onto the face's own plane.
struct Outline {
  std::vector<cv::Point2f> world;      // [mm] world x, y of the outline, in contour order
  std::vector<std::uint8_t> occluded;  // 1: the point lies on an occluding edge
  int hidden = 0;                      // occluded points
  double z = 0;                        // [m] the face's height (median world z)
  int pixels = 0;                      // pixels of the face
  double area_mm2 = 0;                 // [mm^2] of the outline's convex hull
  cv::Mat own;                         // CV_8UC1 the face's pixels, ROI coordinates
};

// The outlines of the top faces in `face` (a layer's pixels inside one contour, ROI
// coordinates): side faces just under the top's edge, shaded darker than the top (which
// shows its paint at full brightness), dropped first (pixels darker than side_shade of the
// face's median), then one outline per remaining face. Contour pixel centres lie half a pixel
// inside the edge: each is pushed out by edge_push_px along its normal (the outward side
// follows from the contour's orientation). A point whose outside, 1..occlusion_reach_px
// along the normal, is higher than the face or is the arm lies on an occluding edge, not on
// the face's own: it bounds the region but is not fitted.
[[nodiscard]] std::vector<Outline> outlines_of(cv::Mat face, const cv::Rect& roi,
                                               const FrameMaps& f);

// The pixels of `mask` inside `contour` (filled), as a new mask of the same size.
[[nodiscard]] cv::Mat filled_within(const std::vector<cv::Point>& contour, const cv::Mat& mask);

// Measures a top face from its outline: the min-area rectangle (or `start`), the sides fitted
// to the visible outline, size class, centre, yaw, level, the distractor tests and a
// confidence. nullopt for what is not a top: a sliver (a side face, a covered block's rim) or
// a face whose centre is under something higher (a block on it, a block in front of it).
[[nodiscard]] std::optional<DetectedBlock> judge(const Outline& face,
                                                 const std::optional<cv::RotatedRect>& start,
                                                 std::size_t colour_index, const FrameMaps& f);

// Touching blocks of one colour and height make one region. Tries 2, 3, 4 cubes: k-means on
// the region's pixels gives each cube's middle; each outline point goes to the nearest
// middle, and each cube's sides are fitted to its own points only (the rest counted as
// occluded), so that the seams, which the outline does not show, come from the sides seen and
// the cube's size. Accepted when every part is a cube; empty when no split works.
[[nodiscard]] std::vector<DetectedBlock> split_touching(const Outline& face, const cv::Rect& roi,
                                                        std::size_t colour_index,
                                                        const FrameMaps& f);

// A bar's footprint: a top of one small cube's width and two small cubes' length, within
// kBarTolerance [mm]. Two small cubes touching with a gap under kBarTolerance make the same.
inline constexpr double kBarTolerance = 4.0;  // [mm]
[[nodiscard]] bool bar_footprint(const Outline& face);

// The seam between two touching cubes `a` and `b` at height `z` [m], sampled every mm along
// the line midway between their centres (4 mm short of their ends). At each sample: the
// darkest pixel within 1 mm of that line over the mean brightness 5 mm to either side (a gap
// shows the cubes' shaded sides or the board in it: darker), and whether a pixel there lies
// kSeamDepth below the tops or off the paint (depth into a wide gap). A seam is seen when
// the median of the brightness ratios is under kSeamShade or a share kSeamShare of the
// samples looks into the gap. (On the twin's renders, a one-piece top's median ratio is
// 0.965..1.0 under the lighting range, a pair's 0.93 at a 0.15 mm gap, under 0.89 from
// 0.25 mm.)
inline constexpr double kSeamShade = 0.94;
inline constexpr double kSeamDepth = 0.008;  // [m]
inline constexpr double kSeamShare = 0.3;
struct SeamSeen {
  int samples = 0;   // along the seam's line
  int deep = 0;      // samples looking into the gap
  double shade = 1;  // median over the samples of the darkest seam pixel over its flanks
  [[nodiscard]] bool seen() const noexcept {
    return samples > 0 && (shade < kSeamShade || static_cast<double>(deep) >= kSeamShare * samples);
  }
};
[[nodiscard]] SeamSeen seam_between(const DetectedBlock& a, const DetectedBlock& b, double z,
                                    const FrameMaps& f);

}  // namespace armlab::host::vision::detail
