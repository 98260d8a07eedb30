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
// per-pixel table when distortion is configured). The board plane z = 0 is evaluated once per
// renderer (neither camera nor board moves), per pixel, with box-filtered coverage of its grid
// lines, edges and base plate; AprilTag pixels near a cell edge are supersampled 4x4 against
// the tag's bitmap (libapriltag's tagStandard41h12 as apriltag_to_image() draws it, on one cell
// of white paper).
// Blocks and arm solids are ray-cast analytically (boxes, cylinders, half-cylinders, arches)
// inside their screen bounding rectangles into a z-buffer; pixels where the visible surface
// changes (silhouettes and face edges) are then supersampled 4x4, so edges are anti-aliased.
// A checkerboard calibration target (Checkerboard) is one more solid, a thin box cast like
// the blocks, whose printed face is textured per pixel and supersampled where a square's
// edge is within reach of the pixel's footprint, as the tags' cells are.
// Faces are Lambert shaded: ambient + directional, normalised so that an upward face (the
// board, a block's top) shows its paint colour exactly. No cast shadows.
//
// The configuration (camera_config.hpp: intrinsics, pose, lighting, the noise model) and the
// checkerboard calibration target (checkerboard.hpp) have their own headers, included here.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "armlab/common/arm_solids.hpp"
#include "armlab/common/camera_model.hpp"
#include "armlab/common/kinematics.hpp"
#include "armlab/hil/camera_config.hpp"
#include "armlab/hil/checkerboard.hpp"
#include "armlab/hil/scene.hpp"

namespace armlab::hil {

// The arm's links as boxes (armlab/common/arm_solids.hpp); the renderer paints them by part.
using kin::arm_solids;
using kin::kArmSolids;
using kin::Solid;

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
    std::array<float, 6> face_shade{};     // Lambert factor of the flat faces 0..5 (-x, +x, ... +z)
    int x0 = 0, y0 = 0, x1 = -1, y1 = -1;  // screen rectangle, inclusive [px]
  };
  struct Hit {
    double t = 0;  // [m] z-depth (rays are (x, y, 1) in the camera frame)
    int face = 0;  // 0..5 the flat faces -x, +x, -y, +y, -z, +z; 6 a curved surface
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

  // Per-frame constants of pass 2: lighting and the noise model (camera_render.cpp).
  struct FrameNoise;

  // ---- objects (camera_objects.cpp) ----
  void build_primitives(std::span<const Block> blocks, std::span<const Solid> arm);
  // Appends a primitive centred on `pose` (world_from_body) unless it is off screen.
  void add_primitive(Kind kind, const Eigen::Isometry3d& pose, const Eigen::Vector3d& half,
                     const std::array<std::uint8_t, 3>& bgr);
  // Pass 1 for primitive `index`: its surface into the z-buffer where it is nearest.
  void rasterise(std::size_t index);
  [[nodiscard]] bool cast(const Primitive& p, const Eigen::Vector3d& dir_cam,
                          Hit& hit) const noexcept;
  // Lambert factor of a primitive's surface with body-frame normal `normal_body`.
  [[nodiscard]] double lambert(const Primitive& p,
                               const Eigen::Vector3d& normal_body) const noexcept;
  // The colour over pixel (col, row) where the visible surface changes: 4 x 4 rays.
  [[nodiscard]] Eigen::Vector3f supersample(int col, int row) noexcept;

  // ---- the checkerboard's print (camera_target.cpp) ----
  void add_target(const Checkerboard& target);
  // Board-frame point (x, y) where the ray with normalised coordinates `ray` meets the
  // printed plane; false when it runs parallel to it or meets it behind the camera.
  [[nodiscard]] bool target_plane(const Eigen::Vector2d& ray, double& x, double& y) const noexcept;
  [[nodiscard]] Eigen::Vector3f target_point(double x, double y) const noexcept;
  // The print's colour over pixel (col, row), unshaded: one sample inside a square, a
  // supersampled footprint near a square's edge.
  [[nodiscard]] Eigen::Vector3f target_pixel(int col, int row) const noexcept;

  // ---- the board (camera_board.cpp) ----
  [[nodiscard]] Eigen::Vector3f board_colour(double x, double y, double hx,
                                             double hy) const noexcept;
  [[nodiscard]] Eigen::Vector3f board_point(double x, double y) const noexcept;
  // The board's colour over pixel (col, row), whose ray has normalised coordinates (xn, yn);
  // `depth` gets the plane's z-depth (infinity when the ray misses it).
  [[nodiscard]] Eigen::Vector3f board_pixel(int col, int row, double xn, double yn,
                                            float& depth) const noexcept;
  // board_view_ and board_depth_: board_pixel at every pixel.
  void build_board_view();

  // ---- rays and frames (camera_render.cpp) ----
  // The constructor's parts: each pixel column's and row's normalised coordinates (and, with
  // distortion, every pixel's undistorted ray); the board's tags as bitmaps with their screen
  // rectangles (ConfigError for a tag id the family does not have).
  void build_ray_tables();
  void load_tags();
  // Normalised undistorted image coordinates (x, y) of the ray through pixel position (u, v).
  [[nodiscard]] Eigen::Vector2d ray_at(double u, double v) const noexcept;
  // ray_at(col, row) of a pixel centre, from the tables.
  [[nodiscard]] Eigen::Vector2d pixel_ray(int col, int row) const noexcept;
  void screen_rect(std::span<const Eigen::Vector3d> world_points, int& x0, int& y0, int& x1,
                   int& y1) const;
  // Sizes the buffers and resets the z-buffer and ids where the last frame drew objects.
  void begin_frame(Frame& out);
  // Pass 2 for one row: colour (anti-aliased where the visible surface changes), lighting,
  // colour noise; the row's depth into depth_.
  void colour_row(int row, const FrameNoise& fn, Frame& out);
  // Depth of one row with noise and dropouts; needs depth_ of the rows beside it.
  void depth_row(int row, const FrameNoise& fn, Frame& out) const;

  CameraConfig config_;
  Board board_;
  Eigen::Isometry3d camera_from_world_;
  Eigen::Matrix3d world_rot_cam_;  // rotation part of world_from_camera
  Eigen::Vector3d centre_;         // camera centre in the world
  std::vector<Tag> tags_;
  std::vector<Eigen::Vector2f> rays_;  // (width + 2) x (height + 2) normalised image coordinates
  // Without distortion: the normalised x of each column, y of each row (pixel centres).
  std::vector<double> col_x_, row_y_;
  std::vector<float> col_du2_;           // [px^2] (col - cx)^2 for the vignette
  Eigen::Vector3f light_gain_{1, 1, 1};  // per channel B, G, R: brightness x white balance
  Eigen::Vector3d light_dir_{0, 0, 1};
  double shade_norm_ = 1;
  double inv_fx_ = 1, inv_fy_ = 1;  // [1/px]
  // Colours as floats (BGR, 0..255): table, mat, grid lines, base plate, tag paper, tag ink.
  Eigen::Vector3f table_f_, surface_f_, grid_f_, plate_f_, white_f_, black_f_;
  // The board as this camera sees it, unlit, per pixel: it depends only on the config's
  // intrinsics, pose and colours and on the board, fixed for the renderer's life. Built by
  // the first render().
  std::vector<Eigen::Vector3f> board_view_;
  std::vector<float> board_depth_;  // [m] z-depth of the board plane, infinity off it

  // Per-frame scratch, reused.
  std::vector<Primitive> prims_;           // this frame's; until begin_frame, the last frame's
  std::vector<std::uint32_t> candidates_;  // supersample: the primitives at its pixel
  std::vector<float> zbuf_;                // [m] z-depth of the nearest object, infinity = none
  std::vector<std::uint32_t> ids_;         // primitive * 8 + face + 1, 0 = board
  std::vector<float> shade_;               // Lambert factor of the object surface at the pixel
  std::vector<float> depth_;               // [m] z-depth of the visible surface (object or board)
  std::vector<std::uint64_t> noise_bits_;  // 2 rows of pixel_bits, colour's row to depth's
  Target target_;                          // valid while a frame with a checkerboard renders
};

}  // namespace armlab::hil
