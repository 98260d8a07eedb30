// Tag detection where the calibration expects the board's tags (the drift check) against the
// full-frame detection, on the twin's rendered frames (noise model on): the same ids, corners,
// centres and decision margins; the windows clipped and merged; quad decimation's corner cost.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "armlab/common/error.hpp"
#include "armlab/hil/camera.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "support/blocks.hpp"
#include "support/twin_frames.hpp"

namespace armlab::host::vision {
namespace {

const workspace::Board& board() {
  return test::twin_board();
}

const TagDetector& detector() {
  static const TagDetector d;
  return d;
}

// Worst differences between two detections of the same tags.
struct TagDiff {
  double corner_px = 0, centre_px = 0, margin = 0;
  int frames = 0, tags = 0;
};

// Expects `got` to report the tags of `want` (ids in order) with corners and centres within
// `tolerance_px` and the same decision margin to 0.5 % (skipped when `margin` is false).
//
// Why not bit for bit: libapriltag's quad fit is sensitive to where the image's origin lies
// (its cluster points are sorted by float slopes about a centroid in image coordinates):
// windows of the same tag with margins of 20, 28, 36, 60 and 200 px give corners that differ
// from the full frame's by 0.0001, 0.044, 0.10, 0.044 and 0.044 px. Most tags agree to
// 1e-4 px; the worst seen is 0.15 px, hence 0.2 px here.
constexpr double kWindowTolerancePx = 0.2;
void compare(const std::vector<TagDetection>& want, const std::vector<TagDetection>& got,
             const std::string& where, double tolerance_px, bool margin, TagDiff& worst) {
  ASSERT_EQ(got.size(), want.size()) << where;
  ++worst.frames;
  for (std::size_t i = 0; i < want.size(); ++i) {
    ASSERT_EQ(got[i].id, want[i].id) << where;
    ++worst.tags;
    double corner = 0;
    for (std::size_t k = 0; k < 4; ++k)
      corner = std::max(corner, cv::norm(got[i].corners[k] - want[i].corners[k]));
    const double centre = cv::norm(got[i].centre - want[i].centre);
    const double dm = std::abs(got[i].decision_margin - want[i].decision_margin);
    worst.corner_px = std::max(worst.corner_px, corner);
    worst.centre_px = std::max(worst.centre_px, centre);
    worst.margin = std::max(worst.margin, dm);
    const std::string tag = where + ", tag " + std::to_string(want[i].id);
    EXPECT_LT(corner, tolerance_px) << tag << ": corner off by " << corner << " px";
    EXPECT_LT(centre, tolerance_px) << tag << ": centre off by " << centre << " px";
    if (margin) {
      EXPECT_LT(dm, 5e-3 * want[i].decision_margin)
          << tag << ": decision margin " << got[i].decision_margin << ", full frame "
          << want[i].decision_margin;
    }
    EXPECT_EQ(got[i].hamming, want[i].hamming) << tag;
  }
}

// A frame of the default mount moved by up to `shift` [m] and turned by up to 2 deg of roll,
// with a few blocks on the board (none on a tag), noise seeded by `seed`.
cv::Mat moved_frame(std::mt19937& rng, double shift, std::uint64_t seed, hil::CameraConfig& c) {
  std::uniform_real_distribution<double> m(-shift, shift), roll(-0.035, 0.035);
  c = test::noisy_camera_config();
  c.noise.seed = seed;
  const Eigen::Vector3d position(0.015, 0.210, 1.000), look_at(0.000, 0.150, 0.000);
  c.world_from_camera =
      hil::look_at_pose(position + Eigen::Vector3d(m(rng), m(rng), m(rng)),
                        look_at + Eigen::Vector3d(m(rng), m(rng), 0), 0.025 + roll(rng));
  hil::CameraRenderer renderer(c, board());
  const std::vector<hil::Block> blocks{
      test::cube(1, hil::Colour::kRed, hil::kLargeBlock, 0.10, 0.10, 0.3),
      test::cube(2, hil::Colour::kBlue, hil::kSmallBlock, -0.15, 0.20, -0.5),
      test::cube(3, hil::Colour::kGreen, hil::kLargeBlock, 0.30, 0.35, 0.1)};
  hil::Frame frame;
  renderer.render(blocks, {}, seed, frame);
  return test::colour_of(frame);
}

TEST(ExpectedTags, MatchTheFullFrameDetectionOverSeededMounts) {
  std::mt19937 rng(20261215);
  TagDiff worst;
  for (int i = 0; i < 8; ++i) {
    // Given a frame calibrated from its own tags
    hil::CameraConfig c;
    const cv::Mat colour = moved_frame(rng, 0.030, static_cast<std::uint64_t>(i + 1), c);
    const std::vector<TagDetection> full = detector().detect(colour);
    ASSERT_EQ(full.size(), 4U) << "mount " << i;
    const Calibration cal = calibrate_extrinsics(full, board(), c.intrinsics);
    // When detecting only where the calibration expects the tags
    const std::vector<TagDetection> near = detect_expected_tags(detector(), colour, cal, board());
    // Then the detections are the full frame's (see kWindowTolerancePx)
    compare(full, near, "mount " + std::to_string(i), kWindowTolerancePx, true, worst);
  }
  std::printf(
      "[ tags ] expected windows against the full frame, %d frames, %d tags: worst corner "
      "%.2g px, centre %.2g px, decision margin %.2g\n",
      worst.frames, worst.tags, worst.corner_px, worst.centre_px, worst.margin);
}

TEST(ExpectedTags, FindTheTagsAfterTheCameraMovesWithinTheMargin) {
  std::mt19937 rng(7);
  TagDiff worst;
  for (int i = 0; i < 6; ++i) {
    // Given a calibration of the default mount and a frame of the camera moved by up to 10 mm
    hil::CameraConfig before, after;
    const cv::Mat first = moved_frame(rng, 0.0, 100, before);
    const Calibration cal = calibrate_extrinsics(detector(), first, board(), before.intrinsics);
    const cv::Mat moved = moved_frame(rng, 0.010, static_cast<std::uint64_t>(i + 200), after);
    // When detecting where the old calibration expects the tags
    const std::vector<TagDetection> near = detect_expected_tags(detector(), moved, cal, board());
    // Then the moved frame's tags are found as the full frame finds them
    compare(detector().detect(moved), near, "moved mount " + std::to_string(i), kWindowTolerancePx,
            true, worst);
  }
  std::printf("[ tags ] after a move of up to 10 mm: %d tags, worst corner %.2g px\n", worst.tags,
              worst.corner_px);
}

TEST(ExpectedTags, WindowsAreClippedAndMergedAndBadInputIsRefused) {
  hil::CameraConfig c;
  std::mt19937 rng(1);
  const cv::Mat colour = moved_frame(rng, 0.0, 1, c);
  const std::vector<TagDetection> full = detector().detect(colour);
  ASSERT_FALSE(full.empty());
  const cv::Point2d at = full[0].centre;
  // Given two overlapping windows over one tag and one running off the image
  const cv::Rect a(static_cast<int>(at.x) - 60, static_cast<int>(at.y) - 60, 120, 120);
  const std::vector<cv::Rect> windows{a, a + cv::Point(7, 5), cv::Rect(-50, -50, 100, 100)};
  // When detecting in them
  const std::vector<TagDetection> got = detector().detect_in(colour, windows);
  // Then the tag is reported once
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].id, full[0].id);
  // and the windows of the board's tags lie within the image
  const Calibration cal = calibrate_extrinsics(full, board(), c.intrinsics);
  const std::vector<cv::Rect> regions = expected_tag_regions(cal, board(), colour.size());
  EXPECT_EQ(regions.size(), board().tags.size());
  for (const cv::Rect& r : regions) EXPECT_EQ(r & cv::Rect(0, 0, colour.cols, colour.rows), r) << r;
  // and a window off the image finds nothing, a bad scale, margin or image type is refused
  EXPECT_TRUE(detector().detect_in(colour, {cv::Rect(-200, -200, 100, 100)}).empty());
  EXPECT_THROW((void)expected_tag_regions(cal, board(), colour.size(), {0.5, 20}), Error);
  EXPECT_THROW((void)expected_tag_regions(cal, board(), colour.size(), {2.0, -1}), Error);
  EXPECT_THROW((void)detector().detect_in(cv::Mat(10, 10, CV_32FC1), {cv::Rect(0, 0, 5, 5)}),
               Error);
  EXPECT_THROW(TagDetector(TagDetectorOptions{1, 0.5F}), Error);
}

TEST(ExpectedTags, QuadDecimationCostsLittleCornerAccuracy) {
  const TagDetector decimated(TagDetectorOptions{1, 2.0F});
  std::mt19937 rng(20261215);
  TagDiff full_frame, windows;
  for (int i = 0; i < 8; ++i) {
    // Given a frame and its full-resolution detection
    hil::CameraConfig c;
    const cv::Mat colour = moved_frame(rng, 0.030, static_cast<std::uint64_t>(i + 1), c);
    const std::vector<TagDetection> full = detector().detect(colour);
    const Calibration cal = calibrate_extrinsics(full, board(), c.intrinsics);
    // When the quads are found at half resolution (edges refined at full), over the whole
    // frame and in the expected windows
    const std::string where = "mount " + std::to_string(i);
    compare(full, decimated.detect(colour), where, 0.5, false, full_frame);
    // Then the corners stay within 0.5 px, and the windows find what the whole frame finds
    const std::vector<TagDetection> half = decimated.detect(colour);
    compare(half, detect_expected_tags(decimated, colour, cal, board()), where + " (windows)",
            kWindowTolerancePx, true, windows);
  }
  std::printf(
      "[ tags ] quad_decimate 2 against 1, %d tags: worst corner %.3f px, centre %.3f px; "
      "windows against the decimated full frame: worst corner %.2g px\n",
      full_frame.tags, full_frame.corner_px, full_frame.centre_px, windows.corner_px);
}

}  // namespace
}  // namespace armlab::host::vision
