// Recorded camera frames: `armlab-hil --record DIR` and --render-checkerboards write each
// frame's colour and depth PNGs and its ground truth as JSON in the recorded folder format of
// armlab/common/recording.hpp (the file names, the JSON's fields and their units are there).
// This is the only translation unit of the emulator that includes OpenCV (the PNGs).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "armlab/common/recording.hpp"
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

using recording::frame_basename;  // "frame_000042"
// The frame's metadata and ground truth as the format has them: the camera's intrinsics and
// pose, the blocks (top centre and yaw from each pose), the arm, the events, and the
// checkerboard with its pose in the camera's frame and its inner corners' pixels.
[[nodiscard]] recording::FrameRecord frame_record(const CameraConfig& camera, std::uint64_t index,
                                                  const FrameTruth& truth);
// The ground truth as JSON text (the .json file's content): recording::to_json(frame_record()).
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
