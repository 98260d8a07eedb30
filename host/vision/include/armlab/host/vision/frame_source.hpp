// Camera frame sources for the lab PC: one interface, two backends.
//   - TwinFrameSource: the workspace twin's RGB-D stream (armlab-hil --camera HOST:PORT,
//     proto/camera.proto), over TCP.
//   - FolderFrameSource: a folder written by armlab-hil --record DIR (the format:
//     armlab/common/recording.hpp), frames in index order.
//
// Conventions
//   - colour: cv::Mat CV_8UC3, BGR; depth: cv::Mat CV_16UC1, z-depth along the optical axis in
//     millimetres, 0 = no data; aligned pixel for pixel with colour.
//   - Pixel coordinates as OpenCV has them: the centre of pixel (col, row) is at (col, row).
//
// Adding a RealSense backend (not implemented): a RealSenseFrameSource in its own translation
// unit and library target, compiled only when find_package(realsense2) succeeds; it would run
// an rs2::pipeline with colour BGR8 and depth Z16 streams, align depth to colour
// (rs2::align(RS2_STREAM_COLOR)), take the intrinsics from the colour stream's
// rs2_intrinsics (fx, fy, ppx, ppy, coeffs for Brown-Conrady), and scale depth units
// (rs2_depth_sensor::get_depth_scale()) to millimetres.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "armlab/common/camera_model.hpp"
#include "armlab/common/kinematics.hpp"

namespace armlab::host::vision {

// The camera model is common's (armlab/common/camera_model.hpp); OpenCV's forms of it:
using camera::Intrinsics;
[[nodiscard]] cv::Matx33d camera_matrix(const Intrinsics& k) noexcept;  // [fx 0 cx; 0 fy cy; 0 0 1]
[[nodiscard]] cv::Mat distortion_mat(const Intrinsics& k);              // 1x5 CV_64F

struct FrameData {
  cv::Mat colour;  // CV_8UC3 BGR
  cv::Mat depth;   // CV_16UC1 [mm], 0 = no data
  Intrinsics intrinsics;
  std::uint64_t index = 0;  // frame number from the source
  double stamp = 0;         // [s] source time of the exposure
  // The arm at the exposure, where the source knows it (a folder recorded by armlab-hil holds
  // it; the live stream does not carry it): for the detector's arm mask.
  std::optional<kin::JointAngles> joints;  // [rad] the arm joints in chain order
  std::optional<double> gripper;           // [rad] the gripper joint
  std::optional<double> finger_offset;     // [m] ArmConfig::finger_offset (to the finger, not
                                           // its pad)
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // The next frame; nullopt when the source has no more (the end of a folder). Throws
  // IoError/ProtocolError/ConfigError when the source fails.
  [[nodiscard]] virtual std::optional<FrameData> next() = 0;
};

// Connects to armlab-hil's camera port and subscribes to colour and depth. next() blocks up to
// `timeout` for a frame; a frame that does not parse or whose sizes disagree with its
// intrinsics is counted (malformed()) and skipped. Throws IoError when the connection fails,
// closes or times out, ProtocolError when the stream's framing breaks.
class TwinFrameSource final : public FrameSource {
 public:
  TwinFrameSource(const std::string& host, std::uint16_t port,
                  std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));
  // "HOST:PORT", as armlab-hil --camera takes it.
  explicit TwinFrameSource(const std::string& host_port,
                           std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));
  ~TwinFrameSource() override;
  TwinFrameSource(const TwinFrameSource&) = delete;
  TwinFrameSource& operator=(const TwinFrameSource&) = delete;

  [[nodiscard]] std::optional<FrameData> next() override;
  [[nodiscard]] std::uint64_t malformed() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A CameraFrame message's bytes (proto/camera.proto) as TwinFrameSource takes them: false,
// `out` unspecified, when they do not parse or the image sizes disagree with the intrinsics.
[[nodiscard]] bool decode_camera_frame(std::string_view message, FrameData& out);

// A recorded frame's JSON (DIR/frame_NNNNNN.json, read by recording::parse_frame_json of
// armlab/common/recording.hpp): the intrinsics, index, stamp and arm fields of FrameData,
// without the images. `index` is the frame's number from its file name (the JSON's own, when
// it has one, wins); `where` names the file in errors. Throws ConfigError naming the file,
// the field and the rule.
[[nodiscard]] FrameData parse_recorded_frame(const std::string& json_text, const std::string& where,
                                             std::uint64_t index);

// Reads DIR/frame_NNNNNN_{colour,depth}.png and DIR/frame_NNNNNN.json in index order, with
// the JSON's joints, gripper and finger_offset when present (FrameData's arm fields).
// The constructor lists the frames (ConfigError when the folder is missing or holds none);
// next() throws IoError/ConfigError naming the file that is missing or bad.
class FolderFrameSource final : public FrameSource {
 public:
  explicit FolderFrameSource(std::filesystem::path dir);

  [[nodiscard]] std::optional<FrameData> next() override;
  [[nodiscard]] const std::vector<std::uint64_t>& indices() const noexcept { return indices_; }
  // Reads frame `index` regardless of the position (also one recorded after the listing);
  // IoError naming the index and the listed range when it is not in the folder.
  [[nodiscard]] FrameData read(std::uint64_t index) const;

 private:
  std::filesystem::path dir_;
  std::vector<std::uint64_t> indices_;
  std::size_t position_ = 0;
};

}  // namespace armlab::host::vision
