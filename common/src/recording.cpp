// The recorded folder's file names and the JSON writer (recording.hpp); the reader is in
// recording_read.cpp.
#include "armlab/common/recording.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "armlab/common/error.hpp"

namespace armlab::recording {

namespace {

constexpr std::string_view kPrefix = "frame_";
constexpr std::string_view kJsonSuffix = ".json";

nlohmann::json matrix(const Eigen::Matrix4d& m) {
  nlohmann::json out = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k < 4; ++k) out.push_back(m(i, k));
  }
  return out;
}

nlohmann::json matrix(const Eigen::Matrix3d& m) {
  nlohmann::json out = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) out.push_back(m(i, k));
  }
  return out;
}

nlohmann::json point(const Eigen::Vector3d& p) {
  return {p.x(), p.y(), p.z()};
}

nlohmann::json intrinsics_json(const camera::Intrinsics& in) {
  return {{"width", in.width},
          {"height", in.height},
          {"fx", in.fx},
          {"fy", in.fy},
          {"cx", in.cx},
          {"cy", in.cy},
          {"distortion", in.distortion}};
}

nlohmann::json block_json(const BlockRecord& b) {
  return {{"id", b.id},
          {"shape", std::string(workspace::to_string(b.shape))},
          {"colour", std::string(workspace::to_string(b.colour))},
          {"size", b.size},
          {"centre", point(b.centre)},
          {"top_centre", point(b.top_centre)},
          {"yaw", b.yaw},
          {"rotation", matrix(b.rotation)},
          {"level", b.level},
          {"held", b.held},
          {"off_board", b.off_board},
          {"support", b.support}};
}

nlohmann::json events_json(const EventCounts& e) {
  return {{"grasps", e.grasps}, {"releases", e.releases}, {"misses", e.misses},
          {"knocks", e.knocks}, {"topples", e.topples},   {"off_board", e.off_board}};
}

nlohmann::json checkerboard_json(const CheckerboardRecord& t) {
  nlohmann::json corners = nlohmann::json::array();
  for (const Eigen::Vector2d& c : t.corners_px) corners.push_back({c.x(), c.y()});
  return {{"inner_cols", t.inner_cols},
          {"inner_rows", t.inner_rows},
          {"square_m", t.square},
          {"margin_m", t.margin},
          {"thickness_m", t.thickness},
          {"world_from_board", matrix(t.world_from_board.matrix())},
          {"camera_from_board", matrix(t.camera_from_board.matrix())},
          {"corners_px", corners}};
}

}  // namespace

std::string frame_basename(std::uint64_t index) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%06llu", static_cast<unsigned long long>(index));
  return name;
}

FrameFiles frame_files(const std::filesystem::path& dir, std::uint64_t index) {
  const std::string base = frame_basename(index);
  return {dir / (base + ".json"), dir / (base + "_colour.png"), dir / (base + "_depth.png")};
}

std::optional<std::uint64_t> frame_index(std::string_view name) noexcept {
  if (name.size() <= kPrefix.size() + kJsonSuffix.size() || !name.starts_with(kPrefix) ||
      !name.ends_with(kJsonSuffix))
    return std::nullopt;
  const std::string_view digits =
      name.substr(kPrefix.size(), name.size() - kPrefix.size() - kJsonSuffix.size());
  std::uint64_t index = 0;
  for (const char c : digits) {
    if (c < '0' || c > '9') return std::nullopt;
    const auto digit = static_cast<std::uint64_t>(c - '0');
    if (index > (UINT64_MAX - digit) / 10) return std::nullopt;  // beyond 2^64 - 1
    index = index * 10 + digit;
  }
  return index;
}

std::vector<std::uint64_t> list_frames(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw ConfigError("recorded folder " + dir.string() + ": not a directory");
  std::vector<std::uint64_t> indices;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (const auto index = frame_index(entry.path().filename().string())) indices.push_back(*index);
  }
  if (ec) throw IoError("recorded folder " + dir.string() + ": " + ec.message());
  if (indices.empty())
    throw ConfigError("recorded folder " + dir.string() + ": no frame_NNNNNN.json files");
  std::sort(indices.begin(), indices.end());
  return indices;
}

std::string to_json(const FrameRecord& r) {
  // nlohmann::json keeps an object's keys sorted, so the order below does not reach the file.
  nlohmann::json j;
  j["index"] = r.index;
  j["stamp_s"] = r.stamp;
  j["intrinsics"] = intrinsics_json(r.intrinsics);
  j["depth_scale_m"] = r.depth_scale;
  j["world_from_camera"] = matrix(r.world_from_camera.matrix());
  if (r.blocks) {
    nlohmann::json blocks = nlohmann::json::array();
    for (const BlockRecord& b : *r.blocks) blocks.push_back(block_json(b));
    j["blocks"] = blocks;
  }
  j["tool"] = matrix(r.tool.matrix());
  if (r.finger_offset) j["finger_offset"] = *r.finger_offset;
  if (r.joints) j["joints"] = *r.joints;
  if (r.gripper) j["gripper"] = *r.gripper;
  j["events"] = events_json(r.events);
  if (r.checkerboard) j["checkerboard"] = checkerboard_json(*r.checkerboard);
  return j.dump(1) + "\n";
}

void write_frame_json(const std::filesystem::path& json_path, const FrameRecord& record) {
  const std::string text = to_json(record);
  std::ofstream out(json_path);
  out << text;
  if (!out) throw IoError("record: cannot write " + json_path.string());
}

}  // namespace armlab::recording
