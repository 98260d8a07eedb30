// Recorded camera frames, the folder format that `armlab-hil --record DIR` writes and the
// host's recorded-folder source reads:
//   DIR/frame_NNNNNN_colour.png   8-bit BGR (3 channels)
//   DIR/frame_NNNNNN_depth.png    16-bit single channel, millimetres, 0 = no data
//   DIR/frame_NNNNNN.json         ground truth: index, stamp_s, intrinsics {width, height,
//                                 fx, fy, cx, cy, distortion[5]}, world_from_camera (4x4
//                                 row-major), blocks [{id, shape, colour, size, centre [m],
//                                 top_centre [m], yaw, rotation (3x3 row-major), level,
//                                 held, off_board, support}], tool (4x4), finger_offset [m]
//                                 (each finger from the tool's centre, to the finger, not its
//                                 pad), events, joints [5] (the arm joints in chain order [rad],
//                                 when the arm is in the world), gripper [rad] (the gripper
//                                 joint, when known), and in a checkerboard view
//                                 (record_checkerboard_views):
//                                 checkerboard {inner_cols, inner_rows, square_m, margin_m,
//                                 thickness_m, world_from_board (4x4), camera_from_board (4x4),
//                                 corners_px [[u, v], ...] (inner corners in OpenCV's order,
//                                 OpenCV's pixel convention)}
// The only translation unit of the emulator that includes OpenCV.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "armlab/hil/camera.hpp"
#include "armlab/hil/world.hpp"

namespace armlab::hil {

struct FrameTruth {
  double stamp = 0;  // [s] emulator time
  std::vector<BlockTruth> blocks;
  WorldEvents events;
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  double finger_offset = 0;                  // [m] ArmConfig::finger_offset's
  std::optional<kin::JointAngles> joints;    // [rad] the arm joints; none: no arm in the world
  std::optional<double> gripper;             // [rad] the gripper joint, when known
  std::optional<Checkerboard> checkerboard;  // the calibration target in view, if any
};

[[nodiscard]] std::string frame_basename(std::uint64_t index);  // "frame_000042"
// The ground truth as JSON text (the .json file's content).
[[nodiscard]] std::string truth_json(const CameraConfig& camera, std::uint64_t index,
                                     const FrameTruth& truth);
// Writes the three files; throws IoError naming the file that could not be written.
void record_frame(const std::filesystem::path& dir, const CameraConfig& camera, const Frame& frame,
                  const FrameTruth& truth);

// Renders `count` views of `target` (its pose ignored) at checkerboard_poses(camera, target,
// count, seed) over the empty board (no blocks, no arm) with the camera's noise and lighting,
// and records them as frames 0..count-1 in `dir` (made if missing). Returns the poses
// (world_from_board). Throws ConfigError on an invalid target, IoError naming the folder or
// file that could not be written.
std::vector<Eigen::Isometry3d> record_checkerboard_views(const std::filesystem::path& dir,
                                                         const CameraConfig& camera,
                                                         const Board& board,
                                                         const Checkerboard& target,
                                                         std::size_t count, std::uint64_t seed);

}  // namespace armlab::hil
