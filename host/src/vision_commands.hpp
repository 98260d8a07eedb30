// armlab-host's camera subcommands (calibrate, birdseye, detect), kept in their own
// translation unit so that main.cpp stays free of OpenCV.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace armlab::host {

struct VisionArgs {
  std::string camera;       // HOST:PORT of armlab-hil --camera, or empty
  std::string folder;       // a folder recorded with --record, or empty
  std::string board;        // board description (YAML)
  std::string calibration;  // calibration YAML to write (calibrate) or read (birdseye, detect)
  std::string output;       // image to write (birdseye)
  double px_per_mm = 1.0;   // birdseye scale
  bool json = false;
  // detect
  std::string annotate;                // annotated image to write, or empty
  std::optional<std::uint64_t> frame;  // frame index in --folder; none: the folder's first
  std::string controller;              // armlab-controller HOST:PORT for the arm mask, or empty
  std::string arm_config;              // arm description (YAML) for the arm mask
  std::string colours;                 // colour model (YAML); empty: config/vision.yaml
};

// Each returns the process exit code; errors throw armlab::Error.
int run_calibrate(const VisionArgs& args);
int run_birdseye(const VisionArgs& args);
int run_detect(const VisionArgs& args);

}  // namespace armlab::host
