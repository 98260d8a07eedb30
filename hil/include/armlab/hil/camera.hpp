// The workspace twin's RGB-D camera: a software renderer of the board, its AprilTags, the
// blocks and the arm's links into aligned colour (8-bit BGR) and depth (16-bit millimetres)
// frames, with a noise model resembling an Intel RealSense L515 (config/camera.yaml).
//
// Conventions
//   - Camera frame as OpenCV has it: x right, y down, z forward along the optical axis.
//     `world_from_camera` maps camera coordinates to the world frame (scene.hpp).
//   - Pixel coordinates as OpenCV has them: the centre of pixel (col, row) is at (col, row);
//     the image spans [-0.5, width - 0.5] x [-0.5, height - 0.5]. (libapriltag reports corners
//     with pixel centres at +0.5: add 0.5 to project() to compare.)
//   - Depth is the z-depth along the optical axis, as a RealSense reports it (not the range
//     along the ray), in millimetres, 0 = no data.
//   - Colour: 8-bit BGR, row-major, 3 bytes a pixel; depth row-major, aligned pixel for pixel.
//
// How it draws (single-threaded, no OpenCV): every pixel casts its ray (undistorted through a
// per-pixel table when distortion is configured). The board plane z = 0 is evaluated
// analytically per pixel with box-filtered coverage of its grid lines, edges and base plate;
// AprilTag pixels near a cell edge are supersampled 4x4 against the tag's bitmap
// (libapriltag's tagStandard41h12 as apriltag_to_image() draws it, on one cell of white paper).
// Blocks and arm solids are ray-cast analytically (boxes, cylinders, half-cylinders, arches)
// inside their screen bounding rectangles into a z-buffer; pixels where the visible surface
// changes (silhouettes and face edges) are then supersampled 4x4, so edges are anti-aliased.
// A checkerboard calibration target (Checkerboard) is one more solid, a thin box cast like
// the blocks, whose printed face is textured per pixel and supersampled where a square's
// edge is within reach of the pixel's footprint, as the tags' cells are.
// Faces are Lambert shaded: ambient + directional, normalised so that an upward face (the
// board, a block's top) shows its paint colour exactly. No cast shadows.
//
// Noise model (noise.enabled). Figures after the L515's published specification as recalled
// here, not checked against the datasheet: range 0.25..9 m, depth unit 0.25 mm, temporal
// noise about 2.5 mm (1 sigma) at 1 m, more with distance.
//   - depth: Gaussian, sigma(z) = depth_sigma_base + depth_sigma_per_m * z (2.5 mm at 1 m
//     with the defaults), then quantised to 1 mm;
//   - dropouts (0): with probability edge_dropout where the depth jumps by more than
//     edge_threshold to a 4-neighbour (the L515 invalidates mixed returns at depth edges),
//     random_dropout elsewhere, and outside depth_range;
//   - colour: Gaussian per pixel and channel, colour_sigma DN.
// The noise of frame k is a pure function of (seed, k, pixel): rendering is deterministic.
// Lighting (always applied, noise or not): brightness gain, colour temperature against the
// camera's fixed 5000 K white balance (warm light boosts red, cool boosts blue), a vignette.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "armlab/common/arm_solids.hpp"
#include "armlab/common/camera_model.hpp"
#include "armlab/common/kinematics.hpp"
#include "armlab/hil/scene.hpp"

namespace armlab::hil {

// The camera model (intrinsics, distortion, projection, the pose convention) is common's.
using camera::Intrinsics;
using camera::look_at_pose;

struct LightingConfig {
  double brightness = 1.0;             // gain on every channel, 0.2..3 (tests: 0.6..1.4)
  double colour_temperature = 5000.0;  // [K] of the light, 2500..10000 (tests: 3000..6500);
                                       // the camera's white balance is fixed at 5000 K
  // Share of the light's colour cast that the white balance leaves in the image, 0..1
  // (0: perfect auto white balance, 1: a white balance locked at 5000 K).
  double white_balance_residual = 0.5;
  double ambient = 0.45;                      // ambient share, >= 0
  double directional = 0.55;                  // directional (Lambert) share, >= 0
  Eigen::Vector3d direction{0.3, -0.4, 1.0};  // world, toward the light (normalised on load)
  double vignette = 0.1;                      // relative darkening at the image corners, 0..0.8
};

struct NoiseConfig {
  bool enabled = true;
  std::uint64_t seed = 1;
  double colour_sigma = 2.0;          // [DN] per channel
  double depth_sigma_base = 0.002;    // [m]
  double depth_sigma_per_m = 0.0005;  // [m/m]
  double edge_threshold = 0.01;       // [m] depth step to a 4-neighbour that counts as an edge
  double edge_dropout = 0.5;          // probability of 0 at an edge pixel, 0..1
  double random_dropout = 0.002;      // probability of 0 elsewhere, 0..1
};

struct CameraConfig {
  std::filesystem::path source;  // file it was loaded from
  double fps = 30.0;             // [Hz]
  // Image size, focal lengths, principal point and distortion (camera.yaml's width, height,
  // intrinsics and distortion).
  Intrinsics intrinsics = camera::factory_intrinsics();
  double depth_min = 0.25, depth_max = 9.0;  // [m] z-depth range with data
  // The mount, as read from pose: position, look_at, roll (see camera.yaml).
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  std::array<std::uint8_t, 3> table_bgr{96, 112, 128};       // the table around the board
  std::array<std::uint8_t, 3> base_plate_bgr{38, 38, 40};    // the arm's base plate
  std::array<std::uint8_t, 3> tag_white_bgr{235, 235, 235};  // tag paper
  std::array<std::uint8_t, 3> tag_black_bgr{20, 20, 20};     // tag ink
  LightingConfig lighting;
  NoiseConfig noise;
};

// Throws ConfigError naming the file, the field and the value.
[[nodiscard]] CameraConfig load_camera_config(const std::filesystem::path& path);
[[nodiscard]] CameraConfig parse_camera_config(const std::string& yaml_text,
                                               const std::string& source_name = "<string>");
[[nodiscard]] std::filesystem::path default_camera_config_path();  // config/camera.yaml

// Pixel of a world point seen by `camera` (with distortion), as CameraRenderer::project;
// nullopt when it is not in front of the camera.
[[nodiscard]] std::optional<Eigen::Vector2d> project_point(const CameraConfig& camera,
                                                           const Eigen::Vector3d& world);

// The arm's links as boxes (armlab/common/arm_solids.hpp); the renderer paints them by part.
using kin::arm_solids;
using kin::kArmSolids;
using kin::Solid;

// A planar checkerboard calibration target, held in front of the camera (intrinsic
// calibration: host/vision/intrinsics.hpp). (inner_cols + 1) x (inner_rows + 1) squares
// alternate black and white, the top-left one black (OpenCV's pattern), printed on a white
// plate with a white border of `margin` around the squares and `thickness` behind the print.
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

struct Frame {
  int width = 0, height = 0;            // [px]
  std::uint64_t index = 0;              // frame number k
  double timestamp = 0;                 // [s] k / fps
  std::vector<std::uint8_t> bgr;        // width * height * 3, row-major BGR
  std::vector<std::uint16_t> depth_mm;  // width * height, [mm] z-depth, 0 = no data
};

class CameraRenderer {
 public:
  // Builds the tag bitmaps and the ray table. Throws ConfigError on an unusable config
  // (e.g. a tag id outside the family).
  CameraRenderer(CameraConfig config, Board board);

  [[nodiscard]] const CameraConfig& config() const noexcept { return config_; }
  [[nodiscard]] const Board& board() const noexcept { return board_; }
  [[nodiscard]] Eigen::Isometry3d camera_from_world() const noexcept { return camera_from_world_; }

  // Lighting and noise may change between frames (e.g. a test sweeping colour temperature).
  // set_lighting throws ConfigError naming the value out of range.
  void set_lighting(const LightingConfig& lighting);
  void set_noise(const NoiseConfig& noise) { config_.noise = noise; }

  // Pixel of a world point (with distortion), nullopt when it is not in front of the camera.
  [[nodiscard]] std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& world) const;
  // The world corners of tag `index` of the board, in libapriltag's order (p[0..3]:
  // the tag's bottom-left, bottom-right, top-right, top-left as apriltag_to_image draws it).
  [[nodiscard]] std::array<Eigen::Vector3d, 4> tag_corners(std::size_t index) const;

  // Renders frame `frame_index`. `out`'s buffers are reused when their size fits. `target`,
  // when given, is drawn as a solid plate like the blocks (z-buffered, shaded, with depth and
  // noise), its squares' edges supersampled; it occludes what lies behind it. Throws
  // ConfigError when `target` is invalid (validate()). Without a target the output does not
  // depend on this option's existence: the same bits as before it.
  void render(std::span<const Block> blocks, std::span<const Solid> arm, std::uint64_t frame_index,
              Frame& out, const Checkerboard* target = nullptr);

 private:
  // kTarget: the checkerboard's plate, a box whose -z face (face 4) carries the print.
  enum class Kind : std::uint8_t { kBox, kCylinder, kSemicircle, kArch, kTarget };
  // One block or arm solid, ready to ray-cast: rays come in camera coordinates.
  struct Primitive {
    Kind kind = Kind::kBox;
    Eigen::Vector3d half = Eigen::Vector3d::Zero();                 // [m] bounding box half extents
    Eigen::Matrix3d body_from_cam = Eigen::Matrix3d::Identity();    // rotation of rays
    Eigen::Matrix3d world_from_body = Eigen::Matrix3d::Identity();  // rotation of normals
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // camera centre in the body frame
    Eigen::Vector3f paint = Eigen::Vector3f::Zero();   // BGR, 0..255
    int x0 = 0, y0 = 0, x1 = -1, y1 = -1;              // screen rectangle, inclusive [px]
  };
  struct Hit {
    double t = 0;  // [m] z-depth (rays are (x, y, 1) in the camera frame)
    int face = 0;
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // body frame, unit
  };
  struct Tag {
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // [m] world
    double cos_yaw = 1, sin_yaw = 0;
    double cell = 0;                       // [m] one bit cell: tag_size / width_at_border
    double paper_half = 0;                 // [m] half the printed square with its white margin
    std::array<std::uint8_t, 81> white{};  // 9 x 9 cells, row-major as apriltag_to_image
    int x0 = 0, y0 = 0, x1 = -1, y1 = -1;  // screen rectangle, inclusive [px]
  };

  // The checkerboard of the frame being rendered, ready to texture.
  struct Target {
    Eigen::Matrix3d board_from_cam = Eigen::Matrix3d::Identity();  // rotation of rays
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();   // camera centre in the board frame
    double square = 0;                                  // [m]
    double x_min = 0, x_max = 0, y_min = 0, y_max = 0;  // [m] the squares, board frame
  };
  static constexpr int kPrintedFace = 4;  // the box's -z face: the board frame's z = 0

  void build_primitives(std::span<const Block> blocks, std::span<const Solid> arm);
  // Appends a primitive centred on `pose` (world_from_body) unless it is off screen.
  void add_primitive(Kind kind, const Eigen::Isometry3d& pose, const Eigen::Vector3d& half,
                     const std::array<std::uint8_t, 3>& bgr);
  void add_target(const Checkerboard& target);
  // Board-frame point (x, y) where the ray with normalised coordinates `ray` meets the
  // printed plane; false when it runs parallel to it or meets it behind the camera.
  [[nodiscard]] bool target_plane(const Eigen::Vector2d& ray, double& x, double& y) const noexcept;
  [[nodiscard]] Eigen::Vector3f target_point(double x, double y) const noexcept;
  // The print's colour over pixel (col, row), unshaded: one sample inside a square, a
  // supersampled footprint near a square's edge.
  [[nodiscard]] Eigen::Vector3f target_pixel(int col, int row) const noexcept;
  // Lambert factor of a primitive's surface with body-frame normal `normal_body`.
  [[nodiscard]] double lambert(const Primitive& p,
                               const Eigen::Vector3d& normal_body) const noexcept;
  // Normalised undistorted image coordinates (x, y) of the ray through pixel position (u, v).
  [[nodiscard]] Eigen::Vector2d ray_at(double u, double v) const noexcept;
  [[nodiscard]] bool cast(const Primitive& p, const Eigen::Vector3d& dir_cam,
                          Hit& hit) const noexcept;
  [[nodiscard]] Eigen::Vector3f board_colour(double x, double y, double hx,
                                             double hy) const noexcept;
  [[nodiscard]] Eigen::Vector3f board_point(double x, double y) const noexcept;
  // The board's colour over pixel (col, row), whose ray has normalised coordinates (xn, yn);
  // `depth` gets the plane's z-depth (infinity when the ray misses it).
  [[nodiscard]] Eigen::Vector3f board_pixel(int col, int row, double xn, double yn,
                                            float& depth) const noexcept;
  [[nodiscard]] Eigen::Vector3f supersample(int col, int row) const noexcept;
  void screen_rect(std::span<const Eigen::Vector3d> world_points, int& x0, int& y0, int& x1,
                   int& y1) const;
  [[nodiscard]] Eigen::Vector3f shade(const Primitive& p,
                                      const Eigen::Vector3d& normal_body) const noexcept;

  CameraConfig config_;
  Board board_;
  Eigen::Isometry3d camera_from_world_;
  Eigen::Matrix3d world_rot_cam_;  // rotation part of world_from_camera
  Eigen::Vector3d centre_;         // camera centre in the world
  std::vector<Tag> tags_;
  std::vector<Eigen::Vector2f> rays_;    // (width + 2) x (height + 2) normalised image coordinates
  Eigen::Vector3f light_gain_{1, 1, 1};  // per channel B, G, R: brightness x white balance
  Eigen::Vector3d light_dir_{0, 0, 1};
  double shade_norm_ = 1;
  double inv_fx_ = 1, inv_fy_ = 1;  // [1/px]
  // Colours as floats (BGR, 0..255): table, mat, grid lines, base plate, tag paper, tag ink.
  Eigen::Vector3f table_f_, surface_f_, grid_f_, plate_f_, white_f_, black_f_;

  // Per-frame scratch, reused.
  std::vector<Primitive> prims_;
  std::vector<float> zbuf_;         // [m] z-depth of the nearest surface
  std::vector<std::uint32_t> ids_;  // primitive * 8 + face + 1, 0 = board
  std::vector<float> shade_;        // Lambert factor of the object surface at the pixel
  Target target_;                   // valid while a frame with a checkerboard renders
};

}  // namespace armlab::hil
