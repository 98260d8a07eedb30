#include "armlab/hil/recorder.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "armlab/common/error.hpp"

namespace armlab::hil {

namespace {

recording::BlockRecord block_record(const BlockTruth& t) {
  recording::BlockRecord b;
  b.id = t.block.id;
  b.shape = t.block.shape;
  b.colour = t.block.colour;
  b.size = t.block.size;
  b.centre = t.block.pose.translation();
  b.rotation = t.block.pose.linear();
  b.top_centre = t.block.pose * Eigen::Vector3d(0, 0, t.block.half_extents().z());
  b.yaw = std::atan2(b.rotation(1, 0), b.rotation(0, 0));
  b.level = t.level;
  b.held = t.held;
  b.off_board = t.off_board;
  b.support = t.support;
  return b;
}

// The target with its pose in the camera's frame and the inner corners that land in front of
// the camera, as the camera's pixels.
recording::CheckerboardRecord checkerboard_record(const CameraConfig& camera,
                                                  const Checkerboard& t) {
  recording::CheckerboardRecord out;
  out.inner_cols = t.inner_cols;
  out.inner_rows = t.inner_rows;
  out.square = t.square;
  out.margin = t.margin;
  out.thickness = t.thickness;
  out.world_from_board = t.world_from_board;
  out.camera_from_board = camera.world_from_camera.inverse() * t.world_from_board;
  for (const Eigen::Vector3d& c : t.inner_corners()) {
    if (const auto px = project_point(camera, c)) out.corners_px.push_back(*px);
  }
  return out;
}

}  // namespace

recording::FrameRecord frame_record(const CameraConfig& camera, std::uint64_t index,
                                    const FrameTruth& truth) {
  recording::FrameRecord r;
  r.index = index;
  r.stamp = truth.stamp;
  r.intrinsics = camera.intrinsics;
  r.world_from_camera = camera.world_from_camera;
  r.blocks.emplace();
  for (const BlockTruth& t : truth.blocks) r.blocks->push_back(block_record(t));
  r.tool = truth.tool;
  r.finger_offset = truth.finger_offset;
  r.joints = truth.joints;
  r.gripper = truth.gripper;
  r.events = {truth.events.grasps, truth.events.releases, truth.events.misses,
              truth.events.knocks, truth.events.topples,  truth.events.off_board};
  if (truth.checkerboard) r.checkerboard = checkerboard_record(camera, *truth.checkerboard);
  return r;
}

std::string truth_json(const CameraConfig& camera, std::uint64_t index, const FrameTruth& truth) {
  return recording::to_json(frame_record(camera, index, truth));
}

void record_frame(const std::filesystem::path& dir, const CameraConfig& camera, const Frame& frame,
                  const FrameTruth& truth) {
  const recording::FrameFiles files = recording::frame_files(dir, frame.index);
  // OpenCV's views over the frame's buffers; imwrite does not modify them.
  const cv::Mat colour(frame.height, frame.width, CV_8UC3,
                       const_cast<std::uint8_t*>(frame.bgr.data()));
  const cv::Mat depth(frame.height, frame.width, CV_16UC1,
                      const_cast<std::uint16_t*>(frame.depth_mm.data()));
  // Fast compression: the emulator records at the camera's rate.
  const std::vector<int> png{cv::IMWRITE_PNG_COMPRESSION, 1};
  if (!cv::imwrite(files.colour.string(), colour, png))
    throw IoError("record: cannot write " + files.colour.string());
  if (!cv::imwrite(files.depth.string(), depth, png))
    throw IoError("record: cannot write " + files.depth.string());
  recording::write_frame_json(files.json, frame_record(camera, frame.index, truth));
  spdlog::trace("recorded {} to {}", frame_basename(frame.index), dir.string());
}

std::vector<Eigen::Isometry3d> record_checkerboard_views(const std::filesystem::path& dir,
                                                         const CameraConfig& camera,
                                                         const Board& board,
                                                         const Checkerboard& target,
                                                         std::size_t count, std::uint64_t seed) {
  const std::vector<Eigen::Isometry3d> poses = checkerboard_poses(camera, target, count, seed);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw IoError("checkerboard views: cannot make the folder " + dir.string());
  CameraRenderer renderer(camera, board);
  Frame frame;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    Checkerboard view = target;
    view.world_from_board = poses[k];
    renderer.render({}, {}, k, frame, &view);
    FrameTruth truth;
    truth.stamp = frame.timestamp;
    truth.checkerboard = view;
    record_frame(dir, camera, frame, truth);
    spdlog::debug("checkerboard view {} of {} written", k + 1, poses.size());
  }
  return poses;
}

}  // namespace armlab::hil
