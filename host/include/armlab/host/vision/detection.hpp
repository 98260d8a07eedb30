// Block detection from an aligned colour + depth frame and an extrinsic calibration.
//
// Method
//   1. Every pixel with depth is converted to world coordinates with the calibration; its
//      height above the board plane (z = 0) is the world z. Pixels of the arm (its FK
//      solids projected into the image, when joint angles are given) are masked out.
//   2. Pixels above min_height whose colour is one of the six paints (hue / saturation /
//      value, calibrated to hil::paint_bgr; low-saturation board and tag pixels rejected)
//      form the foreground. The height map is quantised into layers (tops of cubes at
//      25 / 38 mm multiples), and connected components are taken per layer and per colour,
//      so stacked and touching blocks of different heights or colours separate.
//   3. For each component, its pixels are projected onto the plane of its top face (the
//      median world z of the component) and cv::minAreaRect in world x, y gives the top's
//      centre, size and yaw without perspective distortion (side-face pixels, shaded darker
//      than the top, are dropped first; the yaw is refined by the circular mean of the
//      contour's tangents modulo 90 degrees, the centre and edge by line fits to the four
//      sides). The convex hull's fill of the rectangle and its aspect flag non-cube
//      distractors; a region with something higher inside its hull (the rim of a covered
//      block) is dropped; a non-square region of two or more cubes' area (touching blocks
//      of one colour and height) is split by k-means when every part then looks a cube.
//   4. Size class from the top's edge (25 vs 38 mm); stack level from the top's height.
//
// Conventions: world frame as calibration.hpp; yaw about +z [rad], folded into
// [-pi/4, pi/4) for cubes (a cube's yaw is defined modulo a quarter turn).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "armlab/common/kinematics.hpp"
#include "armlab/hil/scene.hpp"
#include "armlab/host/vision/calibration.hpp"

namespace armlab::host::vision {

enum class SizeClass : std::uint8_t { kSmall, kLarge };  // 25 mm, 38 mm cubes

struct DetectedBlock {
  Eigen::Vector3d top_centre = Eigen::Vector3d::Zero();  // [m] world, centre of the top face
  double yaw = 0;                                        // [rad] in [-pi/4, pi/4)
  SizeClass size = SizeClass::kSmall;
  double edge_mm = 0;  // [mm] mean edge of the top face's min-area rectangle
  hil::Colour colour = hil::Colour::kRed;
  int level = 0;            // 0 on the board, 1 on one block, ...
  double confidence = 0;    // 0..1
  bool distractor = false;  // top face not a cube's square
  int pixels = 0;           // pixels in the top face's region
  double fill = 0;          // top face's area over its min-area rectangle's
  double aspect = 0;        // long over short side of the rectangle
  double fit_rms_mm = 0;    // [mm] residual of the outline to the fitted sides
  double outline_fit = 0;   // share of the visible outline (corners aside) on the sides
  bool occluded = false;    // part of the top is hidden behind something higher
};

struct DetectorOptions {
  double min_height = 0.010;         // [m] above the board to count as an object
  double min_saturation = 90;        // 0..255 HSV saturation for a paint pixel
  double min_value = 40;             // 0..255 HSV value for a paint pixel
  double max_hue_distance = 20;      // OpenCV hue units (0..180) to the nearest paint
  int min_pixels = 80;               // least pixels of a top face
  double layer_tolerance = 0.008;    // [m] a pixel belongs to a top within this below it
  int erode_px = 1;                  // erosion of the layer masks before components
  double arm_margin = 0.01;          // [m] added to the arm solids' half extents for the mask
  double edge_push_px = 0.5;         // [px] contour pixel centres pushed out to the face's edge
  double side_shade = 0.85;          // pixels darker than this share of the top's median are sides
  int occlusion_reach_px = 5;  // outline points with something higher this near are occluded
  double max_occluded_share = 0.05;  // of the outline on occluding edges, still a full view
  // Distractor tests: a cube's top is a square whose outline fits straight sides.
  double min_fill = 0.88;        // top area over its min-area rectangle's, in full view
  double max_aspect = 1.3;       // long over short side
  double max_side_rms = 0.9;     // [mm] outline residual to the fitted sides
  double max_edge_error = 0.15;  // measured edge off the size class's, relative
  // White balance against the board's mat (hil::Board::surface_bgr) within its extent [m].
  bool white_balance = true;
  std::array<double, 3> board_bgr{70, 72, 74};
  double board_x_min = -0.5, board_x_max = 0.5, board_y_min = -0.175, board_y_max = 0.475;
};

// The options with the board's mat colour and extent as the white reference.
[[nodiscard]] DetectorOptions options_for_board(const hil::Board& board,
                                                DetectorOptions options = {});

// Arm state for the mask: joint angles and each finger's offset from the tool centre [m].
struct ArmMask {
  const kin::ArmKinematics* kinematics = nullptr;
  kin::JointAngles q{};
  double finger_offset = 0.02;
};

class BlockDetector {
 public:
  explicit BlockDetector(DetectorOptions options = {});

  // `colour` CV_8UC3 BGR, `depth_mm` CV_16UC1 millimetres (0 = no data), aligned.
  [[nodiscard]] std::vector<DetectedBlock> detect(const cv::Mat& colour, const cv::Mat& depth_mm,
                                                  const Calibration& calibration,
                                                  const std::optional<ArmMask>& arm = {}) const;
  [[nodiscard]] std::vector<DetectedBlock> detect(const FrameData& frame,
                                                  const Calibration& calibration,
                                                  const std::optional<ArmMask>& arm = {}) const {
    return detect(frame.colour, frame.depth, calibration, arm);
  }

  // The paint a BGR pixel matches, nullopt for none (board, tags, table, shadows).
  [[nodiscard]] std::optional<hil::Colour> classify(const cv::Vec3b& bgr) const;

  [[nodiscard]] const DetectorOptions& options() const noexcept { return options_; }

 private:
  DetectorOptions options_;
  std::array<double, 6> paint_hue_{};  // OpenCV hue (0..180) of each paint
};

[[nodiscard]] std::string_view to_string(SizeClass s) noexcept;

// JSON array of {x, y, z (m), yaw (rad), size ("small"/"large"), edge_mm, colour, level,
// confidence, distractor}.
[[nodiscard]] std::string to_json(const std::vector<DetectedBlock>& blocks);

// A copy of `colour` with the detections and tags drawn over it: each block's top face as
// its square (edge_mm at yaw, projected through the calibration) with a cross at its
// centre and a label "<n> <colour> <size> L<level> <confidence>", in white on blocks and
// grey crossed out on distractors; each tag's outline, first corner marked, and its id.
[[nodiscard]] cv::Mat annotate(const cv::Mat& colour, const std::vector<DetectedBlock>& blocks,
                               const Calibration& calibration,
                               const std::vector<TagDetection>& tags = {});

}  // namespace armlab::host::vision
