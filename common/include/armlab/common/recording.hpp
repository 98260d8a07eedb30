// The recorded camera folder: the one description of the format that `armlab-hil --record DIR`
// (and --render-checkerboards) writes and the host's recorded-folder frame source and
// calibrate-colours read. Everything that names the files or reads or writes the JSON goes
// through here; the images themselves are encoded and decoded where OpenCV is (hil's
// recorder, host's vision), so common stays free of it.
//
// A folder holds, per frame NNNNNN (the frame's index, at least six digits, zero-padded):
//   frame_NNNNNN_colour.png   8-bit BGR (3 channels)
//   frame_NNNNNN_depth.png    16-bit single channel, millimetres (depth_scale_m), 0 = no data
//   frame_NNNNNN.json         the frame's metadata and ground truth (FrameRecord): index,
//                             stamp_s, intrinsics {width, height, fx, fy, cx, cy,
//                             distortion[5]}, depth_scale_m, world_from_camera (4x4 row-major),
//                             blocks [{id, shape, colour, size, centre [m], top_centre [m], yaw,
//                             rotation (3x3 row-major), level, held, off_board, support}], tool
//                             (4x4), finger_offset [m], events {grasps, releases, misses,
//                             knocks, topples, off_board}, joints [5] [rad] and gripper [rad]
//                             when known, and in a checkerboard view: checkerboard
//                             {inner_cols, inner_rows, square_m, margin_m, thickness_m,
//                             world_from_board (4x4), camera_from_board (4x4), corners_px
//                             [[u, v], ...] (inner corners in OpenCV's order and pixel
//                             convention)}
// The JSON is an object with its keys in sorted order, indented by one space, ending in a
// newline (nlohmann::json's dump(1)): to_json writes exactly the bytes the recorder always has.
//
// Reading: only `intrinsics` is required (a frame without truth is still a camera frame); every
// other field may be missing (then FrameRecord's default, or nullopt where the type says so),
// but a field that is present must be valid. parse_frame_json refuses with ConfigError naming
// the file, the field's path and its value and the rule it breaks, e.g.
//   "DIR/frame_000007.json: blocks[1].colour: \"pink\" is not a block colour (red, orange, ...)"
// and never lets another exception out (the fuzz target tests/fuzz/recorded_json_fuzz.cpp).
// Units: SI (m, rad, s) except pixels [px] and the depth PNG's millimetres.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "armlab/common/camera_model.hpp"
#include "armlab/common/kinematics.hpp"
#include "armlab/common/workspace.hpp"

namespace armlab::recording {

// [m] per count of the depth PNG: the recorder writes millimetres and the reader refuses others.
inline constexpr double kDepthScale = 0.001;

// ---- files -------------------------------------------------------------------------------

// "frame_000042" for index 42: the three files' common stem.
[[nodiscard]] std::string frame_basename(std::uint64_t index);

struct FrameFiles {
  std::filesystem::path json;    // DIR/frame_NNNNNN.json
  std::filesystem::path colour;  // DIR/frame_NNNNNN_colour.png
  std::filesystem::path depth;   // DIR/frame_NNNNNN_depth.png
};
[[nodiscard]] FrameFiles frame_files(const std::filesystem::path& dir, std::uint64_t index);

// The index of a frame's JSON file name ("frame_42.json", "frame_000042.json": 42); nullopt for
// any other name, or digits beyond 2^64 - 1.
[[nodiscard]] std::optional<std::uint64_t> frame_index(std::string_view file_name) noexcept;

// The indices of DIR's frame_NNNNNN.json files, ascending. Throws ConfigError when DIR is not a
// directory or holds no frame, IoError when it cannot be listed; each names the folder.
[[nodiscard]] std::vector<std::uint64_t> list_frames(const std::filesystem::path& dir);

// ---- metadata ----------------------------------------------------------------------------

struct BlockRecord {
  int id = 0;
  workspace::Shape shape = workspace::Shape::kCube;
  workspace::Colour colour = workspace::Colour::kRed;
  double size = workspace::kSmallBlock;                    // [m] see workspace::Shape
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();        // [m] world, the bounding box's
  Eigen::Vector3d top_centre = Eigen::Vector3d::Zero();    // [m] world, its top face's
  double yaw = 0;                                          // [rad] body x from world x
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // world_from_body
  int level = 0;  // 0 on the board, 1 on one block, ...; -1 held, riding or off the board
  bool held = false;
  bool off_board = false;
  int support = -1;  // id of the block it rests on, -1 for the board
};

// The world's event counters at the frame (hil::WorldEvents).
struct EventCounts {
  std::uint64_t grasps = 0, releases = 0, misses = 0, knocks = 0, topples = 0, off_board = 0;
};

// The calibration target in a checkerboard view (hil::Checkerboard, with its image).
struct CheckerboardRecord {
  int inner_cols = 0, inner_rows = 0;  // inner corners per row and per column
  double square = 0;                   // [m] edge of one square
  double margin = 0;                   // [m] white border around the squares
  double thickness = 0;                // [m] the plate behind the print
  Eigen::Isometry3d world_from_board = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d camera_from_board = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector2d> corners_px;  // [px] the inner corners that are in the image
};

// One frame's JSON. What the reader does with a missing field is in the comments.
struct FrameRecord {
  std::uint64_t index = 0;           // missing: the index in the file name
  double stamp = 0;                  // [s] source time of the exposure; missing: 0
  camera::Intrinsics intrinsics;     // required; camera::validate holds
  double depth_scale = kDepthScale;  // [m] per depth count; only kDepthScale is accepted
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  std::optional<std::vector<BlockRecord>> blocks;          // nullopt: recorded without truth
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();  // world_from_tool
  std::optional<double> finger_offset;     // [m] each finger from the tool's centre (not its pad)
  std::optional<kin::JointAngles> joints;  // [rad] the arm joints in chain order
  std::optional<double> gripper;           // [rad] the gripper joint
  EventCounts events;
  std::optional<CheckerboardRecord> checkerboard;  // in a checkerboard view
};

// The .json file's content: today's bytes (see the top of this file). Optional fields that are
// nullopt are left out.
[[nodiscard]] std::string to_json(const FrameRecord& record);

// Reads a frame's JSON text. `where` names the file in errors; `index` is the frame's number
// from its file name (the JSON's own, when it has one, wins). Throws ConfigError only.
[[nodiscard]] FrameRecord parse_frame_json(std::string_view json_text, const std::string& where,
                                           std::uint64_t index);

// Reads DIR/frame_NNNNNN.json of frame `index` (files.json): IoError when it cannot be read,
// ConfigError as parse_frame_json, both naming the file.
[[nodiscard]] FrameRecord read_frame_json(const std::filesystem::path& json_path,
                                          std::uint64_t index);
// Writes `record` as files.json's content: IoError naming the file when it cannot be written.
void write_frame_json(const std::filesystem::path& json_path, const FrameRecord& record);

}  // namespace armlab::recording
