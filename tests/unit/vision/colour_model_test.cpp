// The detector's colour model (armlab/host/vision/colour_model.hpp): the loader's errors name
// the file, the field and the value; a saved model loads back the same; the learner's centre
// and tolerance from known samples; the region syntax. The learning from a rendered twin
// frame and its detection under the lighting range are in detection_test.cpp.
#include "armlab/host/vision/colour_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <string>

#include "armlab/common/error.hpp"
#include "support/process.hpp"

namespace armlab::host::vision {
namespace {

const char* const kValid = R"(colours:
  red: {hue: 356, tolerance: 40}
  orange: {hue: 24, tolerance: 40}
  yellow: {hue: 54, tolerance: 40}
  green: {hue: 136, tolerance: 40}
  blue: {hue: 214, tolerance: 40}
  violet: {hue: 280, tolerance: 40}
min_saturation: 90
min_value: 40
)";

// The error message of parsing `text`, or "" when it parses.
std::string error_of(const std::string& text) {
  try {
    (void)parse_colour_model(text, "vision.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(ColourModelLoad, TheShippedFileLoadsWithEveryColour) {
  const ColourModel m = load_colour_model(default_colour_model_path());
  for (const workspace::Colour c : workspace::kColours)
    EXPECT_GT(m[c].tolerance, 0) << workspace::to_string(c);
  EXPECT_DOUBLE_EQ(m.min_saturation, 90);
  EXPECT_DOUBLE_EQ(m.min_value, 40);
  EXPECT_DOUBLE_EQ(m[workspace::Colour::kRed].hue, 356);
}

TEST(ColourModelLoad, ErrorsNameTheFileTheFieldAndTheValue) {
  EXPECT_EQ(error_of(kValid), "");
  EXPECT_EQ(error_of(replaced(kValid, "red: {hue: 356", "red: {hue: 400")),
            "vision.yaml: colours.red.hue: 400 is outside 0..360");
  EXPECT_EQ(error_of(replaced(kValid, "blue: {hue: 214, tolerance: 40}",
                              "blue: {hue: 214, tolerance: 0}")),
            "vision.yaml: colours.blue.tolerance: '0' must be above 0 deg");
  EXPECT_EQ(error_of(replaced(kValid, "green: {hue: 136", "green: {hue: teal")),
            "vision.yaml: colours.green.hue: 'teal' is not a number");
  EXPECT_EQ(error_of(replaced(kValid, "violet", "pink")),
            "vision.yaml: colours.pink: unknown colour 'pink' (the colours: red, orange, yellow, "
            "green, blue, violet)");
  EXPECT_EQ(
      error_of(replaced(kValid, "  orange: {hue: 24, tolerance: 40}\n", "")),
      "vision.yaml: colours.orange: missing field (every colour needs a hue and a tolerance)");
  EXPECT_EQ(error_of(replaced(kValid, "min_value: 40", "min_value: 300")),
            "vision.yaml: min_value: 300 is outside 0..255");
  EXPECT_EQ(error_of(replaced(kValid, "min_saturation: 90\n", "")),
            "vision.yaml: min_saturation: missing field");
  EXPECT_EQ(error_of(replaced(kValid, "yellow: {hue: 54, tolerance: 40}", "yellow: {hue: 54}")),
            "vision.yaml: colours.yellow.tolerance: missing field");
  // A colour's name that is not a word (a YAML complex key) or not valid UTF-8
  EXPECT_EQ(error_of(replaced(kValid, "  red: {hue: 356, tolerance: 40}\n",
                              "  ? [red, blue]\n  : {hue: 356, tolerance: 40}\n")),
            "vision.yaml: colours: a colour's name must be a word, got [red, blue]");
  EXPECT_EQ(error_of(replaced(kValid, "violet", "viol\xF4t")),
            "vision.yaml: colours.viol\\xF4t: unknown colour 'viol\\xF4t' (the colours: red, "
            "orange, yellow, green, blue, violet)");
  // yaml-cpp keeps a repeated key, which would have overwritten the first silently
  EXPECT_EQ(error_of(replaced(kValid, "violet: {hue: 280", "red: {hue: 280")),
            "vision.yaml: line 7: 'red' appears twice in one mapping (YAML keys are unique)");
  EXPECT_NE(error_of("colours: [").find("vision.yaml: not valid YAML"), std::string::npos)
      << error_of("colours: [");
  try {
    (void)load_colour_model("/nonexistent/vision.yaml");
    ADD_FAILURE() << "a missing file loaded";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/vision.yaml: cannot open the colour model");
  }
}

TEST(ColourModelSave, ASavedModelLoadsBackTheSame) {
  ColourModel m = parse_colour_model(kValid, "vision.yaml");
  m[workspace::Colour::kOrange] = {23.5, 17.4};  // the file holds 0.1 deg
  m.min_saturation = 75;
  const test::TempDir dir;
  const std::filesystem::path path = std::filesystem::path(dir.path()) / "learnt.yaml";
  save_colour_model(path, m, "two lines\nof comment");
  const ColourModel back = load_colour_model(path);
  for (const workspace::Colour c : workspace::kColours) {
    EXPECT_NEAR(back[c].hue, m[c].hue, 1e-9) << workspace::to_string(c);
    EXPECT_NEAR(back[c].tolerance, m[c].tolerance, 1e-9) << workspace::to_string(c);
  }
  EXPECT_DOUBLE_EQ(back.min_saturation, 75);
  EXPECT_DOUBLE_EQ(back.min_value, 40);
}

TEST(ColourModelHue, NearestCentreWithinItsToleranceAcrossZero) {
  ColourModel m = parse_colour_model(kValid, "vision.yaml");
  EXPECT_EQ(m.colour_of_hue(2), workspace::Colour::kRed);      // 6 deg from 356, 22 from 24
  EXPECT_EQ(m.colour_of_hue(12), workspace::Colour::kOrange);  // 16 from red, 12 from orange
  m[workspace::Colour::kBlue].tolerance = 10;
  m[workspace::Colour::kGreen].tolerance = 10;
  EXPECT_FALSE(m.colour_of_hue(175)) << "39 deg from green, 39 from blue: beyond both";
  EXPECT_DOUBLE_EQ(hue_distance_deg(350, 10), 20);
  EXPECT_DOUBLE_EQ(hue_distance_deg(10, 350), 20);
}

// Pixels of a hue [deg] at full value and the given saturation (0..255).
std::vector<cv::Vec3b> pixels_of_hue(const std::vector<double>& hues, int saturation = 200) {
  cv::Mat hsv(1, static_cast<int>(hues.size()), CV_8UC3);
  for (std::size_t i = 0; i < hues.size(); ++i)
    hsv.at<cv::Vec3b>(0, static_cast<int>(i)) =
        cv::Vec3b(static_cast<std::uint8_t>(std::lround(hues[i] / 2) % 180),
                  static_cast<std::uint8_t>(saturation), 220);
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return {bgr.begin<cv::Vec3b>(), bgr.end<cv::Vec3b>()};
}

TEST(ColourModelLearn, CentreIsTheCircularMeanAndTheToleranceCoversTheSpread) {
  const ColourModel base = parse_colour_model(kValid, "vision.yaml");
  // Given: red pixels spread 350..10 deg (across zero), too few green ones, grey ones.
  std::vector<double> hues;
  for (int i = 0; i < 200; ++i) hues.push_back(std::fmod(350 + 20.0 * i / 199 + 360, 360));
  std::vector<ColourSamples> samples{{workspace::Colour::kRed, pixels_of_hue(hues)},
                                     {workspace::Colour::kGreen, pixels_of_hue({130, 132})},
                                     {workspace::Colour::kRed, pixels_of_hue({0, 0, 0}, 20)}};
  // When
  const LearntModel m = learn_colour_model(samples, base);
  // Then: red learnt around 0 deg, the grey pixels ignored, green kept from the base.
  ASSERT_EQ(m.learnt.size(), 1u);
  const LearntColour& red = m.learnt[0];
  EXPECT_EQ(red.colour, workspace::Colour::kRed);
  EXPECT_EQ(red.samples, 203u);
  EXPECT_EQ(red.chromatic, 200u);
  EXPECT_LT(hue_distance_deg(red.learnt.hue, 0), 1.0) << red.learnt.hue;
  EXPECT_NEAR(red.deviation, 10, 1.01) << "the 99th percentile of |hue - centre|";
  const LearnOptions o;
  EXPECT_NEAR(red.learnt.tolerance, o.margin * red.deviation + o.slack, 1e-9);
  EXPECT_DOUBLE_EQ(m.model[workspace::Colour::kRed].hue, red.learnt.hue);
  EXPECT_EQ(m.kept.size(), 5u);
  EXPECT_DOUBLE_EQ(m.model[workspace::Colour::kGreen].hue, 136);
  EXPECT_DOUBLE_EQ(m.model.min_saturation, 90);
}

TEST(ColourModelRegion, ParsesAndNamesWhatIsWrong) {
  const ColourRegion r = parse_colour_region("violet:600,340,12,8");
  EXPECT_EQ(r.colour, workspace::Colour::kViolet);
  EXPECT_EQ(r.rect, cv::Rect(600, 340, 12, 8));
  const auto error = [](const std::string& text) {
    try {
      (void)parse_colour_region(text);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error("pink:1,2,3,4"), "region 'pink:1,2,3,4': unknown colour 'pink'");
  EXPECT_EQ(error("red:1,2,x,4"),
            "region 'red:1,2,x,4': 'x' is not a pixel count (x,y,w,h: integers, 0 or more)");
  EXPECT_EQ(error("red:1,2,3"),
            "region 'red:1,2,3': '' is not a pixel count (x,y,w,h: integers, 0 or more)");
  EXPECT_EQ(error("red 1,2,3,4"),
            "region 'red 1,2,3,4': expected COLOUR:x,y,w,h (pixels), e.g. red:600,340,12,12");
  EXPECT_EQ(error("red:1,2,0,4"), "region 'red:1,2,0,4': width and height must be at least 1 px");
  const cv::Mat image(720, 1280, CV_8UC3, cv::Scalar(1, 2, 3));
  EXPECT_EQ(region_samples(image, {r}).at(0).bgr.size(), 96u);
  try {
    (void)region_samples(image, {parse_colour_region("red:1275,0,10,10")});
    ADD_FAILURE() << "a region off the image was sampled";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "region red:1275,0,10,10 leaves the 1280x720 image");
  }
}

}  // namespace
}  // namespace armlab::host::vision
