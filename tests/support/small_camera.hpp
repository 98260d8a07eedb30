// The twin's camera at a quarter of its configured size, for tests that run its render
// thread: the same code, a sixteenth of the pixels.
#pragma once

#include "armlab/hil/camera_config.hpp"

namespace armlab::test {

inline hil::CameraConfig small_camera() {
  hil::CameraConfig c = hil::load_camera_config(hil::default_camera_config_path());
  hil::Intrinsics& k = c.intrinsics;
  k.width /= 4;
  k.height /= 4;
  k.fx /= 4;
  k.fy /= 4;
  k.cx /= 4;
  k.cy /= 4;
  c.fps = 20;
  return c;
}

}  // namespace armlab::test
