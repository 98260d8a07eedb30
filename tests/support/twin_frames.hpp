// Frames of the twin's camera rendered in process, for the vision tests and benchmarks:
// the board, the camera description with its noise model on, and a rendered frame's pixels
// as OpenCV images (copied), as a frame source would give them. Test-only: the host's
// vision sees the twin only through its camera stream or a recorded folder.
#pragma once

#include <opencv2/core.hpp>

#include "armlab/hil/camera.hpp"
#include "armlab/hil/scene.hpp"
#include "armlab/host/vision/frame_source.hpp"

namespace armlab::test {

inline const workspace::Board& twin_board() {
  static const workspace::Board b = workspace::load_board(workspace::default_board_path());
  return b;
}

inline hil::CameraConfig noisy_camera_config() {
  hil::CameraConfig c = hil::load_camera_config(hil::default_camera_config_path());
  c.noise.enabled = true;
  return c;
}

// A rendered frame as a frame source gives it (the pixels copied), with the camera's
// intrinsics.
inline host::vision::FrameData to_frame_data(const hil::Frame& frame,
                                             const hil::CameraConfig& camera) {
  host::vision::FrameData out;
  out.colour =
      cv::Mat(frame.height, frame.width, CV_8UC3, const_cast<std::uint8_t*>(frame.bgr.data()))
          .clone();
  out.depth = cv::Mat(frame.height, frame.width, CV_16UC1,
                      const_cast<std::uint16_t*>(frame.depth_mm.data()))
                  .clone();
  out.intrinsics = camera.intrinsics;
  out.index = frame.index;
  out.stamp = frame.timestamp;
  return out;
}

inline cv::Mat colour_of(const hil::Frame& f) {
  return to_frame_data(f, hil::CameraConfig{}).colour;
}
inline cv::Mat depth_of(const hil::Frame& f) {
  return to_frame_data(f, hil::CameraConfig{}).depth;
}

}  // namespace armlab::test
