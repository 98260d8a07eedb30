// armlab-host calibrate-intrinsics, kept in its own translation unit so that main.cpp stays
// free of OpenCV.
#pragma once

#include <string>

namespace armlab::host {

struct IntrinsicsArgs {
  std::string folder;           // checkerboard images (vision::load_calibration_images)
  std::string pattern = "9x6";  // inner corners, COLSxROWS
  double square = 0.025;        // [m] edge of one square
  std::string output;           // intrinsics YAML to write, or empty
  bool free_k3 = false;         // fit k3 too
  bool json = false;
};

// Returns the process exit code; errors throw armlab::Error.
int run_calibrate_intrinsics(const IntrinsicsArgs& args);

}  // namespace armlab::host
