// armlab-host calibrate-colours: learns the detector's colour model (config/vision.yaml) from
// a frame whose blocks' colours are known: a frame recorded by armlab-hil --record with its
// truth, and/or regions a person marks. Kept in its own translation unit (OpenCV).
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace armlab::host {

struct ColourArgs {
  std::string folder;                  // a folder recorded with armlab-hil --record, or empty
  std::optional<std::uint64_t> frame;  // its frame index; none: the folder's first
  std::string camera;                  // armlab-hil --camera HOST:PORT (regions only), or empty
  std::string calibration;             // calibration YAML; empty: solved from the frame's tags
  std::string board;                   // board description (YAML)
  std::string base;                    // colour model whose thresholds and other colours stay
  std::vector<std::string> regions;    // "COLOUR:x,y,w,h" [px]
  bool no_truth = false;               // ignore the recorded truth (regions only)
  std::string output;                  // colour model YAML to write, or empty
  bool json = false;
};

// Adds the subcommand with its options bound to `args`; run it when it was given.
CLI::App* add_calibrate_colours(CLI::App& app, ColourArgs& args);
// Returns the process exit code; errors throw armlab::Error. `json`: the top-level --json.
int run_calibrate_colours(const ColourArgs& args, bool json);

}  // namespace armlab::host
