// Plots of recorded joint angles (the course report's teach-and-repeat figure): one curve
// per joint against time, written as PNG.
#pragma once

#include <string>
#include <vector>

namespace armlab::host {

struct JointRecording {
  std::vector<std::string> joints;
  std::vector<double> time;                   // [s]
  std::vector<std::vector<double>> position;  // [rad] per sample, one per joint
};

// Reads the CSV `armlab-host record` writes (header "t,<joint>,...", one row per sample).
// Throws armlab::Error naming the line on malformed input.
[[nodiscard]] JointRecording read_recording(const std::string& csv_path);
// Draws it (width x height pixels) and writes a PNG; throws armlab::Error when it cannot.
void plot_recording(const JointRecording& rec, const std::string& png_path, int width = 1200,
                    int height = 600);

}  // namespace armlab::host
