#include "armlab/hil/recorder.hpp"

#include <spdlog/spdlog.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "armlab/common/error.hpp"

namespace armlab::hil {

namespace {

nlohmann::json matrix(const Eigen::Matrix4d& m) {
  nlohmann::json out = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k < 4; ++k) out.push_back(m(i, k));
  }
  return out;
}

}  // namespace

std::string frame_basename(std::uint64_t index) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%06llu", static_cast<unsigned long long>(index));
  return name;
}

std::string truth_json(const CameraConfig& camera, std::uint64_t index, const FrameTruth& truth) {
  nlohmann::json j;
  j["index"] = index;
  j["stamp_s"] = truth.stamp;
  const Intrinsics& in = camera.intrinsics;
  j["intrinsics"] = {{"width", in.width},
                     {"height", in.height},
                     {"fx", in.fx},
                     {"fy", in.fy},
                     {"cx", in.cx},
                     {"cy", in.cy},
                     {"distortion", in.distortion}};
  j["depth_scale_m"] = 0.001;
  j["world_from_camera"] = matrix(camera.world_from_camera.matrix());
  nlohmann::json blocks = nlohmann::json::array();
  for (const BlockTruth& t : truth.blocks) {
    const Eigen::Vector3d c = t.block.pose.translation();
    const Eigen::Matrix3d r = t.block.pose.linear();
    const Eigen::Vector3d top = t.block.pose * Eigen::Vector3d(0, 0, t.block.half_extents().z());
    nlohmann::json rot = nlohmann::json::array();
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) rot.push_back(r(i, k));
    }
    blocks.push_back({{"id", t.block.id},
                      {"shape", std::string(to_string(t.block.shape))},
                      {"colour", std::string(to_string(t.block.colour))},
                      {"size", t.block.size},
                      {"centre", {c.x(), c.y(), c.z()}},
                      {"top_centre", {top.x(), top.y(), top.z()}},
                      {"yaw", std::atan2(r(1, 0), r(0, 0))},
                      {"rotation", rot},
                      {"level", t.level},
                      {"held", t.held},
                      {"off_board", t.off_board},
                      {"support", t.support}});
  }
  j["blocks"] = blocks;
  j["tool"] = matrix(truth.tool.matrix());
  j["finger_offset"] = truth.finger_offset;
  if (truth.joints) j["joints"] = *truth.joints;
  if (truth.gripper) j["gripper"] = *truth.gripper;
  j["events"] = {{"grasps", truth.events.grasps},   {"releases", truth.events.releases},
                 {"misses", truth.events.misses},   {"knocks", truth.events.knocks},
                 {"topples", truth.events.topples}, {"off_board", truth.events.off_board}};
  if (truth.checkerboard) {
    const Checkerboard& t = *truth.checkerboard;
    const Eigen::Isometry3d camera_from_board =
        camera.world_from_camera.inverse() * t.world_from_board;
    nlohmann::json corners = nlohmann::json::array();
    for (const Eigen::Vector3d& c : t.inner_corners()) {
      const auto px = project_point(camera, c);
      if (px) corners.push_back({px->x(), px->y()});
    }
    j["checkerboard"] = {{"inner_cols", t.inner_cols},
                         {"inner_rows", t.inner_rows},
                         {"square_m", t.square},
                         {"margin_m", t.margin},
                         {"thickness_m", t.thickness},
                         {"world_from_board", matrix(t.world_from_board.matrix())},
                         {"camera_from_board", matrix(camera_from_board.matrix())},
                         {"corners_px", corners}};
  }
  return j.dump(1) + "\n";
}

void record_frame(const std::filesystem::path& dir, const CameraConfig& camera, const Frame& frame,
                  const FrameTruth& truth) {
  const std::string base = frame_basename(frame.index);
  // OpenCV's views over the frame's buffers; imwrite does not modify them.
  const cv::Mat colour(frame.height, frame.width, CV_8UC3,
                       const_cast<std::uint8_t*>(frame.bgr.data()));
  const cv::Mat depth(frame.height, frame.width, CV_16UC1,
                      const_cast<std::uint16_t*>(frame.depth_mm.data()));
  const std::filesystem::path colour_path = dir / (base + "_colour.png");
  const std::filesystem::path depth_path = dir / (base + "_depth.png");
  // Fast compression: the emulator records at the camera's rate.
  const std::vector<int> png{cv::IMWRITE_PNG_COMPRESSION, 1};
  if (!cv::imwrite(colour_path.string(), colour, png))
    throw IoError("record: cannot write " + colour_path.string());
  if (!cv::imwrite(depth_path.string(), depth, png))
    throw IoError("record: cannot write " + depth_path.string());
  const std::filesystem::path json_path = dir / (base + ".json");
  std::ofstream out(json_path);
  out << truth_json(camera, frame.index, truth);
  if (!out) throw IoError("record: cannot write " + json_path.string());
  spdlog::trace("recorded {} to {}", base, dir.string());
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
