// Block detection from an aligned colour + depth frame and an extrinsic calibration.
//
// Method
//   1. White balance: per-channel gains that bring the board's mat (a grey of known colour,
//      detector_options) to its reference, measured on pixels that depth puts on the board
//      plane; the light's brightness and colour cast are taken out before colour is judged.
//   2. Every paint pixel (its hue against the colour model's centres and tolerances,
//      config/vision.yaml, colour_model.hpp; unsaturated board, tag and table pixels and dark
//      ones rejected) gets its height above the board plane (z = 0) from depth through the
//      calibration. Pixels of the arm (its FK solids, kin::arm_solids, projected into the
//      image, when joint angles are given) are masked out.
//   3. Per colour, connected components; in each, top faces are peeled from the highest down:
//      a layer is the pixels within layer_tolerance of a height taken at the 90th percentile
//      and re-centred on their median (so the band sits evenly on the depth noise), closed
//      against single-pixel holes. Side faces just under a top's edge, shaded darker than the
//      top, are dropped; every remaining face is measured on its own.
//   4. A face's outline is projected onto the face's own plane (world x, y at its height), so
//      perspective does not distort it. Outline points whose outside is higher (a taller
//      neighbour in front of it, the arm) lie on occluding edges and are not fitted. From the
//      min-area rectangle, the four sides are fitted as two perpendicular pairs of parallel
//      lines, sharing one orientation (least squares, iterated with a 3-sigma gate): yaw from
//      that orientation, the edge from opposite sides, the centre from opposite sides or, when
//      one side is hidden, from the other side and the size class's edge.
//   5. Not a top: a sliver, or a face whose middle lies under something standing over its own
//      square (a block on it, the arm). Not a cube (distractor): a round or oblong top in full
//      view (fill of its rectangle, aspect), sides that do not fit straight lines, an edge
//      that is neither cube's. A region of touching blocks of one colour and height is split:
//      k-means (2..4) gives each part's middle, each outline point goes to the part whose
//      square it is nearest, and each part's sides are fitted to its own points.
//      Two small cubes whose region is a bar's footprint (25 x 50 mm) stand only when the
//      seam between them shows in shading or depth (docs/design.md); else it is one bar.
//   6. Size class from the edge (25 vs 38 mm); stack level from the top's height.
//   7. A distractor's shape (workspace::Shape, every one as tall as its top is long) from its
//      top: a round top (fill of its rectangle near pi/4) about as long as wide is a
//      cylinder's; an oblong one (about twice as long as wide) is a semicircle's when round
//      (the half disk), an arch's when full (its rectangle). Its centre and long axis come
//      from the outline's min-area rectangle; a semicircle's curve side from which long side
//      the outline runs along (the flat face runs the whole length, the curve touches it in
//      the middle only). Told from a partly hidden top, the shape is a guess.
//
// Conventions: world frame as calibration.hpp; yaw about +z [rad], folded into
// [-pi/4, pi/4) for cubes (a cube's yaw is defined modulo a quarter turn). For the other
// shapes the yaw is their body x (workspace.hpp: the long axis of an oblong top), in
// [-pi/2, pi/2) for an arch (symmetric), in [-pi, pi) for a semicircle (its body +y, toward
// the curve, at yaw + pi/2), 0 for a cylinder.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "armlab/common/kinematics.hpp"
#include "armlab/common/workspace.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "armlab/host/vision/colour_model.hpp"

namespace armlab::host::vision {

struct DetectedBlock {
  Eigen::Vector3d top_centre = Eigen::Vector3d::Zero();  // [m] world, centre of the top face
  double yaw = 0;                                        // [rad] in [-pi/4, pi/4)
  workspace::BlockSize size = workspace::BlockSize::kSmall;
  double edge_mm = 0;  // [mm] mean edge of the top face's min-area rectangle; other shapes:
                       // its long side (their size: workspace.hpp)
  workspace::Colour colour = workspace::Colour::kRed;
  int level = 0;                                     // 0 on the board, 1 on one block, ...
  double confidence = 0;                             // 0..1
  bool distractor = false;                           // top face not a cube's square
  workspace::Shape shape = workspace::Shape::kCube;  // a distractor's: see the file's comment
  int pixels = 0;                                    // pixels in the top face's region
  double fill = 0;         // top face's area over its min-area rectangle's
  double aspect = 0;       // long over short side of the rectangle
  double fit_rms_mm = 0;   // [mm] residual of the outline to the fitted sides
  double outline_fit = 0;  // share of the visible outline (corners aside) on the sides
  bool occluded = false;   // part of the top is hidden behind something higher
};

// The stack level (cubes under it) of a cube top of edge `size` [m] whose top face is at
// `top_height` [m] above the board: the count of cubes whose heights sum closest to
// top_height - size. Up to kMixedStackLevels any mix of 25 and 38 mm cubes no smaller than
// the top; above, cubes of the top's size (see the definition for why).
inline constexpr int kMixedStackLevels = 6;
[[nodiscard]] int stack_level(double top_height, double size);

struct DetectorOptions {
  ColourModel colours;               // the paints (config/vision.yaml); none by default
  double min_height = 0.010;         // [m] above the board to count as an object
  int min_pixels = 80;               // least pixels of a top face
  double layer_tolerance = 0.008;    // [m] a pixel belongs to a top within this below it
  int erode_px = 1;                  // erosion of the layer masks before components
  double arm_margin = 0.01;          // [m] added to the arm solids' half extents for the mask
  double edge_push_px = 0.5;         // [px] contour pixel centres pushed out to the face's edge
  double side_shade = 0.85;          // pixels darker than this share of the top's median are sides
  int occlusion_reach_px = 5;        // outline points with something higher this near are occluded
  double max_occluded_share = 0.05;  // of the outline on occluding edges, still a full view
  // Distractor tests: a cube's top is a square whose outline fits straight sides.
  double min_fill = 0.88;        // top area over its min-area rectangle's, in full view
  double max_aspect = 1.3;       // long over short side
  double max_side_rms = 0.9;     // [mm] outline residual to the fitted sides
  double max_edge_error = 0.15;  // measured edge off the size class's, relative
  // White balance against the board's mat (workspace::Board::surface_bgr) within its extent [m].
  bool white_balance = true;
  std::array<double, 3> board_bgr{70, 72, 74};
  double board_x_min = -0.5, board_x_max = 0.5, board_y_min = -0.175, board_y_max = 0.475;
};

// The options with the colour model and the board's mat colour and extent as the white
// reference.
[[nodiscard]] DetectorOptions detector_options(const ColourModel& colours,
                                               const workspace::Board& board,
                                               DetectorOptions options = {});

// `colour` with per-channel gains that bring the board's mat, as the frame shows it, to its
// reference colour (options.board_bgr): the light's brightness and colour cast measured on a
// surface known to be grey, on the pixels that depth puts on the board plane inside the
// board's extent. `colour` unchanged when fewer than 200 such pixels are found.
[[nodiscard]] cv::Mat white_balanced(const cv::Mat& colour, const cv::Mat& depth_mm,
                                     const Calibration& calibration,
                                     const DetectorOptions& options);

// Arm state for the mask: joint angles and each finger's offset from the tool centre [m].
struct ArmMask {
  const kin::ArmKinematics* kinematics = nullptr;
  kin::JointAngles q{};
  double finger_offset = 0.02;
};

class BlockDetector {
 public:
  // Throws std::invalid_argument when a colour of options.colours has no tolerance (a
  // default ColourModel: load config/vision.yaml).
  explicit BlockDetector(DetectorOptions options);

  // `colour` CV_8UC3 BGR, `depth_mm` CV_16UC1 millimetres (0 = no data), aligned.
  [[nodiscard]] std::vector<DetectedBlock> detect(const cv::Mat& colour, const cv::Mat& depth_mm,
                                                  const Calibration& calibration,
                                                  const std::optional<ArmMask>& arm = {}) const;
  [[nodiscard]] std::vector<DetectedBlock> detect(const FrameData& frame,
                                                  const Calibration& calibration,
                                                  const std::optional<ArmMask>& arm = {}) const {
    return detect(frame.colour, frame.depth, calibration, arm);
  }

  // The colour a (white-balanced) BGR pixel matches, nullopt for none (board, tags, table,
  // shadows).
  [[nodiscard]] std::optional<workspace::Colour> classify(const cv::Vec3b& bgr) const;

  [[nodiscard]] const DetectorOptions& options() const noexcept { return options_; }

 private:
  DetectorOptions options_;
};

// JSON array of {x, y, z (m), yaw (rad), size ("small"/"large"), edge_mm, colour, level,
// confidence, distractor, shape}.
[[nodiscard]] std::string to_json(const std::vector<DetectedBlock>& blocks);

// A copy of `colour` with the detections and tags drawn over it: each block's top face as
// its square (edge_mm at yaw, projected through the calibration; a semicircle's or an arch's
// as its rectangle) with a cross at its centre and a label "<n> <colour> <size or shape>
// L<level> <confidence>", in white on blocks and grey crossed out on distractors; each tag's
// outline, first corner marked, and its id.
[[nodiscard]] cv::Mat annotate(const cv::Mat& colour, const std::vector<DetectedBlock>& blocks,
                               const Calibration& calibration,
                               const std::vector<TagDetection>& tags = {});

}  // namespace armlab::host::vision
