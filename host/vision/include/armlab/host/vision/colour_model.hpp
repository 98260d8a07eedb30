// The block detector's colour model: what each block colour looks like to this camera under
// this light, after the white balance on the board's mat. It comes from configuration
// (config/vision.yaml), written by `armlab-host calibrate-colours` from a frame whose blocks'
// colours are known, so that a real camera is set up without a code change.
//
// Space: HSV as OpenCV computes it from 8-bit BGR. Hue is unchanged when a pixel's R, G and B
// are scaled together, which is what shading (a block's darker sides), exposure and the
// light's brightness do to a matte paint; so each colour is a hue centre and a tolerance,
// and achromatic pixels (the grey mat, grid lines, the tags' black and white, the table,
// shadows) are rejected by a least saturation and a least value before hue is judged.
// (CIE Lab's a*b* scale with lightness, so one centre would not hold a shaded side.)
//
// YAML (config/vision.yaml):
//   colours:            # every colour of workspace::kColours, by workspace::to_string name
//     red: {hue: 356, tolerance: 40}    # [deg] hue centre in 0..360, tolerance in (0, 180]
//     ...
//   min_saturation: 90  # 0..255, OpenCV's 8-bit HSV saturation of a paint pixel, at least
//   min_value: 40       # 0..255, its value (brightness), at least
#pragma once

#include <array>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "armlab/common/workspace.hpp"
#include "armlab/host/vision/calibration.hpp"

namespace armlab::host::vision {

struct ColourClass {
  double hue = 0;        // [deg] 0..360, the hue centre
  double tolerance = 0;  // [deg] a pixel's hue within this of the centre may be this colour
};

struct ColourModel {
  std::array<ColourClass, workspace::kColours.size()> colours{};  // in kColours order
  double min_saturation = 90;  // 0..255 (8-bit HSV): less is board, tag, table
  double min_value = 40;       // 0..255 (8-bit HSV): less is a shadow or a tag's black

  [[nodiscard]] ColourClass& operator[](workspace::Colour c) noexcept {
    return colours[static_cast<std::size_t>(c)];
  }
  [[nodiscard]] const ColourClass& operator[](workspace::Colour c) const noexcept {
    return colours[static_cast<std::size_t>(c)];
  }
  // The colour whose centre is nearest to `hue_deg` among those within their tolerance.
  [[nodiscard]] std::optional<workspace::Colour> colour_of_hue(double hue_deg) const noexcept;
};

// Distance between two hues on the circle [deg], 0..180.
[[nodiscard]] double hue_distance_deg(double a, double b) noexcept;

// Throws ConfigError naming the file, the field and the value (every colour present once,
// hue in [0, 360), tolerance in (0, 180], thresholds in 0..255).
[[nodiscard]] ColourModel parse_colour_model(const std::string& yaml_text,
                                             const std::string& source_name);
[[nodiscard]] ColourModel load_colour_model(const std::filesystem::path& path);
[[nodiscard]] std::string colour_model_yaml(const ColourModel& model, const std::string& comment);
// Throws IoError naming the file when it cannot be written. `comment`: the header's lines.
void save_colour_model(const std::filesystem::path& path, const ColourModel& model,
                       const std::string& comment = {});
[[nodiscard]] std::filesystem::path default_colour_model_path();  // config/vision.yaml

// ---- Learning the model ---------------------------------------------------------------------

// Pixels known to be one colour, in a white-balanced frame (white_balance in detection.hpp).
struct ColourSamples {
  workspace::Colour colour = workspace::Colour::kRed;
  std::vector<cv::Vec3b> bgr;
};

struct LearnOptions {
  double coverage = 0.99;     // share of a colour's samples whose hue the tolerance holds
  double margin = 2.0;        // the tolerance is this times that deviation, plus `slack`
  double slack = 8.0;         // [deg] for a light the frame did not show
  double min_tolerance = 12;  // [deg]
  double max_tolerance = 45;  // [deg]
  std::size_t min_samples = 50;
};

struct LearntColour {
  workspace::Colour colour = workspace::Colour::kRed;
  std::size_t samples = 0;    // pixels given
  std::size_t chromatic = 0;  // of them, at least min_saturation and min_value
  ColourClass learnt;         // centre: circular mean of their hues; tolerance per LearnOptions
  double deviation = 0;       // [deg] the coverage quantile of their hue's distance to the centre
};

struct LearntModel {
  ColourModel model;                    // `base` with the learnt colours replaced
  std::vector<LearntColour> learnt;     // one per colour that had enough samples, kColours order
  std::vector<workspace::Colour> kept;  // colours without (enough) samples: base's entry kept
};

// Learns each sampled colour's centre and tolerance from the samples' hues (only those that
// pass base's min_saturation and min_value count); the thresholds and the colours without
// min_samples chromatic samples stay as in `base`. Samples of one colour may come in several
// ColourSamples (they are pooled).
[[nodiscard]] LearntModel learn_colour_model(const std::vector<ColourSamples>& samples,
                                             const ColourModel& base,
                                             const LearnOptions& options = {});

// A block whose colour is known (a twin frame's truth): a cube upright on its bottom face.
struct KnownBlock {
  workspace::Colour colour = workspace::Colour::kRed;
  double size = workspace::kSmallBlock;                  // [m] edge
  Eigen::Vector3d top_centre = Eigen::Vector3d::Zero();  // [m] world
  double yaw = 0;                                        // [rad] about +z
};

// The pixels of each block's top face in `balanced` (the white-balanced frame): the square
// `inset` [m] inside its edges projected through the calibration, keeping the pixels whose
// depth puts them on the top (within 3 mm; a top partly hidden by a taller neighbour or
// covered by another block gives only what is its own). One ColourSamples per block.
[[nodiscard]] std::vector<ColourSamples> top_face_samples(const cv::Mat& balanced,
                                                          const cv::Mat& depth_mm,
                                                          const Calibration& calibration,
                                                          const std::vector<KnownBlock>& blocks,
                                                          double inset = 0.004);

// A rectangle of pixels a person marked as one colour ("--region red:612,300,12,12").
struct ColourRegion {
  workspace::Colour colour = workspace::Colour::kRed;
  cv::Rect rect;  // [px]
};
// Parses "COLOUR:x,y,w,h"; throws armlab::Error naming the text and what is wrong.
[[nodiscard]] ColourRegion parse_colour_region(const std::string& text);
// The pixels of each region in `balanced`; throws armlab::Error when one leaves the image.
[[nodiscard]] std::vector<ColourSamples> region_samples(const cv::Mat& balanced,
                                                        const std::vector<ColourRegion>& regions);

}  // namespace armlab::host::vision
