// Intrinsic calibration from checkerboard views against the workspace twin's renderer (noise
// model on): the twin's checkerboard target and its seeded poses, the corners found in its
// frames, the camera recovered from them (pinhole and RealSense-like distortion), errors
// naming the images, the YAML round trip and the image folder.
//
// ARMLAB_INTRINSIC_VIEWS=N changes the number of rendered views per calibration (default 18),
// ARMLAB_INTRINSIC_SEED=S the seed of their poses (default 0: the committed figures).
//
// Bounds: over seeds 0, 100, ..., 1100 (18 views each) the worst errors were fx 0.54 px,
// fy 0.61 px (0.07 %), cx 0.44 px, cy 0.51 px, RMS 0.053 px, corners 0.05 px mean and
// 0.16 px max, distortion displacement 0.43 px (pinhole, spurious) and 0.36 px (distorted),
// whole model 1.3 px at the image's corners. The bounds below leave a margin over those.
#include "armlab/host/vision/intrinsics.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>

#include "armlab/common/error.hpp"
#include "armlab/hil/camera.hpp"
#include "armlab/hil/recorder.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "armlab/host/vision/frame_source.hpp"
#include "support/process.hpp"
#include "support/twin_frames.hpp"

namespace armlab::host::vision {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::size_t view_count() {
  if (const char* n = std::getenv("ARMLAB_INTRINSIC_VIEWS"))
    return static_cast<std::size_t>(std::max(3, std::atoi(n)));
  return 18;
}

std::uint64_t seed_offset() {
  if (const char* s = std::getenv("ARMLAB_INTRINSIC_SEED"))
    return static_cast<std::uint64_t>(std::strtoull(s, nullptr, 10));
  return 0;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Views {
  hil::CameraConfig camera;
  hil::Checkerboard target;              // its pose: that of the last view
  std::vector<Eigen::Isometry3d> poses;  // world_from_board of each view
  std::vector<CalibrationImage> images;  // "view_NN", in pose order
  double render_seconds = 0;             // [s] all views
};

// Renders `count` views of the default 9x6 target at checkerboard_poses(camera, count, seed).
Views render_views(const hil::CameraConfig& camera, std::size_t count, std::uint64_t seed) {
  Views v;
  v.camera = camera;
  v.poses = hil::checkerboard_poses(camera, v.target, count, seed);
  hil::CameraRenderer renderer(camera, test::twin_board());
  hil::Frame frame;
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < v.poses.size(); ++k) {
    v.target.world_from_board = v.poses[k];
    renderer.render({}, {}, k, frame, &v.target);
    char name[32];
    std::snprintf(name, sizeof name, "view_%02zu", k);
    v.images.push_back({name, test::colour_of(frame)});
  }
  v.render_seconds = seconds_since(t0);
  return v;
}

// The default camera (config/camera.yaml, noise on): a pinhole.
const Views& pinhole_views() {
  static const Views v =
      render_views(test::noisy_camera_config(), view_count(), 11 + seed_offset());
  return v;
}

// The same camera with a lens distortion of a RealSense colour camera's magnitude: about
// 30 px of radial displacement at the image's corners, and a little decentring.
constexpr std::array<double, 5> kLensDistortion{0.1, -0.05, 0.0005, -0.0003, 0.0};
const Views& distorted_views() {
  static const Views v = [] {
    hil::CameraConfig c = test::noisy_camera_config();
    c.intrinsics.distortion = kLensDistortion;
    return render_views(c, view_count(), 12 + seed_offset());
  }();
  return v;
}

// Pixel of the normalised undistorted image point (x, y) through `k`'s model.
cv::Point2d model_pixel(const Intrinsics& k, const cv::Point2d& xy) {
  std::vector<cv::Point2d> out;
  cv::projectPoints(std::vector<cv::Point3d>{{xy.x, xy.y, 1.0}}, cv::Vec3d(0, 0, 0),
                    cv::Vec3d(0, 0, 0), cv::Mat(camera_matrix(k)), distortion_mat(k), out);
  return out[0];
}

// The true camera's rays through a 33 x 19 grid of pixels spanning the whole image (its
// edges and corners included), as normalised undistorted image points.
std::vector<std::pair<cv::Point2d, cv::Point2d>> grid_rays(const Intrinsics& truth) {
  std::vector<cv::Point2d> pixels, rays;
  for (int j = 0; j <= 18; ++j) {
    for (int i = 0; i <= 32; ++i)
      pixels.emplace_back((truth.width - 1) * i / 32.0, (truth.height - 1) * j / 18.0);
  }
  cv::undistortPoints(
      pixels, rays, cv::Mat(camera_matrix(truth)), distortion_mat(truth), cv::noArray(),
      cv::noArray(), cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-14));
  std::vector<std::pair<cv::Point2d, cv::Point2d>> out;
  for (std::size_t i = 0; i < pixels.size(); ++i) out.emplace_back(pixels[i], rays[i]);
  return out;
}

struct ModelAgreement {
  double distortion_px = 0;  // max |distortion displacement, recovered - true| [px]
  double mapping_px = 0;     // max |recovered model's pixel of a true ray - its true pixel| [px]
  double true_displacement_px = 0;  // max |true distortion displacement| [px], for scale
};

// Compares two camera models by where they map rays over the whole image (not by their
// coefficients, which trade off against each other). The distortion displacement of a ray
// x under model m: K_m distort_m(x) - K_m x.
ModelAgreement compare_models(const Intrinsics& truth, const Intrinsics& recovered) {
  Intrinsics truth_pinhole = truth, recovered_pinhole = recovered;
  truth_pinhole.distortion = {};
  recovered_pinhole.distortion = {};
  ModelAgreement a;
  for (const auto& [pixel, ray] : grid_rays(truth)) {
    const cv::Point2d rec = model_pixel(recovered, ray);
    const cv::Point2d d_true = model_pixel(truth, ray) - model_pixel(truth_pinhole, ray);
    const cv::Point2d d_rec = rec - model_pixel(recovered_pinhole, ray);
    a.distortion_px = std::max(a.distortion_px, cv::norm(d_rec - d_true));
    a.mapping_px = std::max(a.mapping_px, cv::norm(rec - pixel));
    a.true_displacement_px = std::max(a.true_displacement_px, cv::norm(d_true));
  }
  return a;
}

// The detected corners against the renderer's projection of the target's inner corners;
// a 9x6 board may be found from either end (180 degrees apart): the nearer order counts.
struct CornerErrors {
  double mean = 0, max = 0;  // [px]
};
CornerErrors corner_errors(const Views& v, const IntrinsicsCalibration& c) {
  CornerErrors e;
  std::size_t n = 0;
  for (const CalibrationView& view : c.views) {
    const std::size_t k = static_cast<std::size_t>(std::stoi(view.name.substr(5)));
    hil::Checkerboard t = v.target;
    t.world_from_board = v.poses[k];
    std::vector<cv::Point2d> truth;
    for (const Eigen::Vector3d& p : t.inner_corners()) {
      const Eigen::Vector2d px = *hil::project_point(v.camera, p);
      truth.emplace_back(px.x(), px.y());
    }
    double forward = 0, backward = 0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      forward += cv::norm(cv::Point2d(view.corners[i]) - truth[i]);
      backward += cv::norm(cv::Point2d(view.corners[i]) - truth[truth.size() - 1 - i]);
    }
    const bool reversed = backward < forward;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const double d =
          cv::norm(cv::Point2d(view.corners[i]) - truth[reversed ? truth.size() - 1 - i : i]);
      e.mean += d;
      e.max = std::max(e.max, d);
      ++n;
    }
  }
  e.mean /= static_cast<double>(std::max<std::size_t>(n, 1));
  return e;
}

// The board's centre in the camera frame, recovered and true [m] (the centre does not
// depend on which end the corners were found from).
double worst_centre_error_mm(const Views& v, const IntrinsicsCalibration& c) {
  const Eigen::Vector3d centre_b((v.target.inner_cols - 1) * v.target.square / 2,
                                 (v.target.inner_rows - 1) * v.target.square / 2, 0);
  const Eigen::Isometry3d camera_from_world = v.camera.world_from_camera.inverse();
  double worst = 0;
  for (const CalibrationView& view : c.views) {
    const std::size_t k = static_cast<std::size_t>(std::stoi(view.name.substr(5)));
    const Eigen::Vector3d truth = camera_from_world * v.poses[k] * centre_b;
    worst = std::max(worst, (view.camera_from_board * centre_b - truth).norm() * 1e3);
  }
  return worst;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no exception)";
}

// ---- the twin's checkerboard ----------------------------------------------------------------

TEST(IntrinsicCheckerboard, PosesAreVariedFullyVisibleAndReachTheImageCorners) {
  // Given the default camera and 9x6 target
  const hil::CameraConfig camera = test::noisy_camera_config();
  const hil::Checkerboard target;
  // When drawing 45 poses (five rounds of the 3 x 3 image cells)
  const std::vector<Eigen::Isometry3d> poses = hil::checkerboard_poses(camera, target, 45, 3);
  ASSERT_EQ(poses.size(), 45u);
  const Eigen::Isometry3d camera_from_world = camera.world_from_camera.inverse();
  const Eigen::Vector3d centre_b(4 * target.square, 2.5 * target.square, 0);
  double min_margin = 1e9, max_tilt = 0, min_depth = 1e9, max_depth = 0;
  // Nearest corner to each image corner: top-left, top-right, bottom-left, bottom-right;
  // and to each image edge: left, top, right, bottom.
  std::array<double, 4> reach{1e9, 1e9, 1e9, 1e9}, edge{1e9, 1e9, 1e9, 1e9};
  const double w = camera.intrinsics.width - 1.0, h = camera.intrinsics.height - 1.0;
  for (const Eigen::Isometry3d& pose : poses) {
    hil::Checkerboard t = target;
    t.world_from_board = pose;
    const Eigen::Isometry3d cb = camera_from_world * pose;
    const double depth = (cb * centre_b).z();
    min_depth = std::min(min_depth, depth), max_depth = std::max(max_depth, depth);
    max_tilt = std::max(max_tilt, std::acos(std::clamp(cb.linear()(2, 2), -1.0, 1.0)) * 180 / kPi);
    for (const Eigen::Vector3d& p : t.inner_corners()) {
      const Eigen::Vector2d px = *hil::project_point(camera, p);
      min_margin = std::min({min_margin, px.x(), px.y(), w - px.x(), h - px.y()});
      edge[0] = std::min(edge[0], px.x()), edge[1] = std::min(edge[1], px.y());
      edge[2] = std::min(edge[2], w - px.x()), edge[3] = std::min(edge[3], h - px.y());
      reach[0] = std::min(reach[0], std::hypot(px.x(), px.y()));
      reach[1] = std::min(reach[1], std::hypot(w - px.x(), px.y()));
      reach[2] = std::min(reach[2], std::hypot(px.x(), h - px.y()));
      reach[3] = std::min(reach[3], std::hypot(w - px.x(), h - px.y()));
    }
  }
  std::printf(
      "[ checkerboard ] 45 poses: depth %.3f..%.3f m, tilt up to %.1f deg, inner corners >= "
      "%.1f px inside, nearest to the image edges %.0f %.0f %.0f %.0f px and corners %.0f %.0f "
      "%.0f %.0f px\n",
      min_depth, max_depth, max_tilt, min_margin, edge[0], edge[1], edge[2], edge[3], reach[0],
      reach[1], reach[2], reach[3]);
  // Then the board stays 0.35..0.8 m deep, tilted within the combined 40 + 40 deg
  EXPECT_GE(min_depth, 0.35);
  EXPECT_LE(max_depth, 0.8);
  EXPECT_GT(max_tilt, 25.0) << "the poses are hardly tilted";
  EXPECT_LT(max_tilt, 57.0);
  // And every inner corner is inside the image by more than the 8 px the outer squares keep
  EXPECT_GT(min_margin, 8.0) << "an inner corner is " << min_margin << " px from the border";
  // And corners come within 60 px of each image edge and 130 px of each image corner (of
  // the 734 px from the centre), where the distortion is largest
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_LT(edge[i], 60.0) << "image edge " << i << " (left, top, right, bottom)";
    EXPECT_LT(reach[i], 130.0) << "image corner " << i << " (tl, tr, bl, br)";
  }
  // And the poses are a function of the seed
  EXPECT_TRUE(hil::checkerboard_poses(camera, target, 45, 3)[7].matrix() == poses[7].matrix());
  EXPECT_FALSE(hil::checkerboard_poses(camera, target, 45, 4)[7].isApprox(poses[7], 1e-6));
}

TEST(IntrinsicCheckerboard, RendersPrintAndDepthAndOccludesWhatIsBehind) {
  const hil::CameraConfig camera = test::noisy_camera_config();
  hil::CameraRenderer renderer(camera, test::twin_board());
  hil::Block block;
  block.colour = hil::Colour::kRed;
  block.pose.translation() = Eigen::Vector3d(0.05, 0.17, hil::kSmallBlock / 2);
  const std::vector<hil::Block> blocks{block};
  hil::Frame without, behind, with;
  // Given a target behind the camera (off screen): the frame keeps every bit
  hil::Checkerboard target;
  target.world_from_board = camera.world_from_camera * Eigen::Translation3d(0, 0, -0.5);
  renderer.render(blocks, {}, 4, without);
  renderer.render(blocks, {}, 4, behind, &target);
  EXPECT_EQ(without.bgr, behind.bgr);
  EXPECT_EQ(without.depth_mm, behind.depth_mm);
  // When the target faces the camera 0.5 m away, square (4, 3) (white) centred on the axis
  target.world_from_board = camera.world_from_camera *
                            Eigen::Translation3d(-3.5 * target.square, -2.5 * target.square, 0.5);
  renderer.render(blocks, {}, 4, with, &target);
  const cv::Mat depth = test::depth_of(with);
  const auto pixel = [&](const Eigen::Vector3d& world) {
    const Eigen::Vector2d px = *renderer.project(world);
    return cv::Point2d(px.x(), px.y());
  };
  const auto grey = [&](const cv::Point2d& p) {
    const std::size_t i =
        static_cast<std::size_t>(std::lround(p.y)) * static_cast<std::size_t>(with.width) +
        static_cast<std::size_t>(std::lround(p.x));
    return (with.bgr[i * 3] + with.bgr[i * 3 + 1] + with.bgr[i * 3 + 2]) / 3.0;
  };
  const double s = target.square;
  const cv::Point2d white = pixel(target.world_from_board * Eigen::Vector3d(3.5 * s, 2.5 * s, 0));
  const cv::Point2d black = pixel(target.world_from_board * Eigen::Vector3d(2.5 * s, 2.5 * s, 0));
  const cv::Point2d border =
      pixel(target.world_from_board * Eigen::Vector3d(-s - target.margin / 2, 2.5 * s, 0));
  // Then the print shows dark and light squares and a light border
  EXPECT_LT(grey(black), 50.0) << "square (3, 3)";
  EXPECT_GT(grey(white), 170.0) << "square (4, 3)";
  EXPECT_GT(grey(border), 170.0) << "the border";
  // And depth reads the plate's z-depth, 500 mm (median of 5 x 5 against the noise)
  for (const cv::Point2d& p : {black, white, border}) {
    const auto d = sample_depth(depth, p, 2);
    ASSERT_TRUE(d.has_value());
    EXPECT_NEAR(*d * 1e3, 500.0, 3.0) << "at (" << p.x << ", " << p.y << ")";
  }
  // And the block behind it is hidden: the target's depth and colour where the block was
  const cv::Point2d top = pixel(block.pose.translation() + Eigen::Vector3d(0, 0, 0.0125));
  EXPECT_GT(*sample_depth(test::depth_of(without), top, 2), 0.9);
  EXPECT_NEAR(*sample_depth(depth, top, 2), 0.5, 0.003);
  // And pixels far from the target keep their bits (noise is per pixel, not per frame)
  for (const cv::Point2d& p : {cv::Point2d(20, 20), cv::Point2d(1260, 700)}) {
    const std::size_t i = static_cast<std::size_t>(p.y) * static_cast<std::size_t>(with.width) +
                          static_cast<std::size_t>(p.x);
    EXPECT_EQ(with.bgr[i * 3], without.bgr[i * 3]);
    EXPECT_EQ(with.depth_mm[i], without.depth_mm[i]);
  }
  // And an invalid target is refused, naming the field
  target.inner_cols = 1;
  EXPECT_NE(message_of([&] { renderer.render(blocks, {}, 4, with, &target); }).find("inner_cols 1"),
            std::string::npos);
}

// ---- calibration ----------------------------------------------------------------------------

TEST(IntrinsicCalibration, RecoversTheTwinsPinholeCamera) {
  // Given noisy views of the target at seeded poses, through the default (pinhole) camera
  const Views& v = pinhole_views();
  const Intrinsics truth = v.camera.intrinsics;
  // When calibrating
  const auto t0 = std::chrono::steady_clock::now();
  const IntrinsicsCalibration c = calibrate_intrinsics(v.images, {9, 6}, v.target.square);
  const double calibrate_seconds = seconds_since(t0);
  const Intrinsics& k = c.intrinsics;
  const CornerErrors corners = corner_errors(v, c);
  const ModelAgreement model = compare_models(truth, k);
  const double centre_mm = worst_centre_error_mm(v, c);
  double worst_view = 0;
  for (const CalibrationView& view : c.views) worst_view = std::max(worst_view, view.rms);
  std::printf(
      "[ intrinsics ] pinhole, %zu views (render %.2f s, calibrate %.2f s): fx %+.3f fy %+.3f "
      "cx %+.3f cy %+.3f px (sigma %.2f %.2f %.2f %.2f), RMS %.4f px (worst view %.4f), corners "
      "mean %.3f max %.3f px, model over the image %.3f px, distortion %.3f px, board centre "
      "%.2f mm\n",
      c.views.size(), v.render_seconds, calibrate_seconds, k.fx - truth.fx, k.fy - truth.fy,
      k.cx - truth.cx, k.cy - truth.cy, c.sigma.fx, c.sigma.fy, c.sigma.cx, c.sigma.cy, c.rms,
      worst_view, corners.mean, corners.max, model.mapping_px, model.distortion_px, centre_mm);
  // Then the pattern is found in every view
  EXPECT_EQ(c.views.size(), v.images.size());
  EXPECT_TRUE(c.not_found.empty());
  EXPECT_EQ(k.width, truth.width);
  EXPECT_EQ(k.height, truth.height);
  // And the focal lengths are within 0.15 % and the principal point within 1.5 px of the truth
  EXPECT_NEAR(k.fx, truth.fx, 0.0015 * truth.fx) << "fx " << k.fx << " vs " << truth.fx;
  EXPECT_NEAR(k.fy, truth.fy, 0.0015 * truth.fy) << "fy " << k.fy << " vs " << truth.fy;
  EXPECT_NEAR(k.cx, truth.cx, 1.5) << "cx " << k.cx << " vs " << truth.cx;
  EXPECT_NEAR(k.cy, truth.cy, 1.5) << "cy " << k.cy << " vs " << truth.cy;
  // And the corners reproject within 0.15 px RMS, found within 0.1 px mean of the truth
  EXPECT_LT(c.rms, 0.15) << "RMS " << c.rms << " px";
  EXPECT_LT(worst_view, 0.25) << "worst view RMS " << worst_view << " px";
  EXPECT_LT(corners.mean, 0.1) << "mean corner error " << corners.mean << " px";
  EXPECT_LT(corners.max, 0.4) << "max corner error " << corners.max << " px";
  // And the (spurious) distortion moves no point by 0.5 px, and the whole model maps every
  // ray within 2 px of the truth, out to the image's corners
  EXPECT_LT(model.distortion_px, 0.5) << "distortion " << model.distortion_px << " px";
  EXPECT_LT(model.mapping_px, 2.0) << "model error over the image " << model.mapping_px << " px";
  // And the board poses put its centre within 2 mm of the truth
  EXPECT_LT(centre_mm, 2.0) << "board centre " << centre_mm << " mm off";
}

TEST(IntrinsicCalibration, RecoversARealSenseLikeLensDistortion) {
  // Given noisy views through the camera with k1 0.1, k2 -0.05 and a little decentring
  const Views& v = distorted_views();
  const Intrinsics truth = v.camera.intrinsics;
  // When calibrating (k3 fixed at 0, as by default)
  const auto t0 = std::chrono::steady_clock::now();
  const IntrinsicsCalibration c = calibrate_intrinsics(v.images, {9, 6}, v.target.square);
  const double calibrate_seconds = seconds_since(t0);
  const Intrinsics& k = c.intrinsics;
  const ModelAgreement model = compare_models(truth, k);
  const CornerErrors corners = corner_errors(v, c);
  // And, for contrast, as a pinhole (the error a calibration without distortion would make)
  Intrinsics pinhole = k;
  pinhole.distortion = {};
  const ModelAgreement ignored = compare_models(truth, pinhole);
  std::printf(
      "[ intrinsics ] distorted, %zu views (render %.2f s, calibrate %.2f s): fx %+.3f fy %+.3f "
      "cx %+.3f cy %+.3f px, k1 %.4f k2 %.4f p1 %.5f p2 %.5f (true %.4f %.4f %.5f %.5f), RMS "
      "%.4f px, corners mean %.3f max %.3f px; distortion displacement up to %.1f px agrees "
      "within %.3f px, model over the image %.3f px (%.1f px without distortion)\n",
      c.views.size(), v.render_seconds, calibrate_seconds, k.fx - truth.fx, k.fy - truth.fy,
      k.cx - truth.cx, k.cy - truth.cy, k.distortion[0], k.distortion[1], k.distortion[2],
      k.distortion[3], truth.distortion[0], truth.distortion[1], truth.distortion[2],
      truth.distortion[3], c.rms, corners.mean, corners.max, model.true_displacement_px,
      model.distortion_px, model.mapping_px, ignored.mapping_px);
  EXPECT_EQ(c.views.size(), v.images.size());
  // Then the distortion is real (tens of pixels at the corners) and recovered within 0.5 px
  // everywhere over the image, judged by where it moves points
  EXPECT_GT(model.true_displacement_px, 15.0);
  EXPECT_LT(model.distortion_px, 0.5)
      << "distortion displacement differs by up to " << model.distortion_px << " px";
  // And the whole model maps every ray within 2 px of the truth (30 px ignoring distortion)
  EXPECT_LT(model.mapping_px, 2.0) << "model error over the image " << model.mapping_px << " px";
  EXPECT_GT(ignored.mapping_px, 10.0);
  // And the pinhole part is as good as without distortion
  EXPECT_NEAR(k.fx, truth.fx, 0.0015 * truth.fx) << "fx " << k.fx << " vs " << truth.fx;
  EXPECT_NEAR(k.fy, truth.fy, 0.0015 * truth.fy) << "fy " << k.fy << " vs " << truth.fy;
  EXPECT_NEAR(k.cx, truth.cx, 1.5) << "cx " << k.cx << " vs " << truth.cx;
  EXPECT_NEAR(k.cy, truth.cy, 1.5) << "cy " << k.cy << " vs " << truth.cy;
  EXPECT_LT(c.rms, 0.15) << "RMS " << c.rms << " px";
  EXPECT_LT(corners.mean, 0.1) << "mean corner error " << corners.mean << " px";
  EXPECT_LT(corners.max, 0.4) << "max corner error " << corners.max << " px";
}

TEST(IntrinsicCalibration, NamesTheImagesWithoutThePatternAndNeedsEnoughViews) {
  // Given three views of the target and one frame of the bare board
  const Views& v = pinhole_views();
  hil::CameraRenderer renderer(v.camera, test::twin_board());
  hil::Frame frame;
  renderer.render({}, {}, 0, frame);
  std::vector<CalibrationImage> images(v.images.begin(), v.images.begin() + 3);
  images.insert(images.begin() + 1, CalibrationImage{"bare_board.png", test::colour_of(frame)});
  // When calibrating with the default minimum of five views
  const std::string m = message_of([&] {
    (void)calibrate_intrinsics(images, {9, 6}, v.target.square);
  });
  // Then the error counts the views, states the rule and names the image without the board
  EXPECT_NE(m.find("9x6 pattern was found in 3 of 4 images"), std::string::npos) << m;
  EXPECT_NE(m.find("need at least 5"), std::string::npos) << m;
  EXPECT_NE(m.find("not found in: bare_board.png"), std::string::npos) << m;
  // And with a minimum of three, it calibrates and lists the image it skipped
  IntrinsicsOptions three;
  three.min_images = 3;
  const IntrinsicsCalibration c = calibrate_intrinsics(images, {9, 6}, v.target.square, three);
  EXPECT_EQ(c.not_found, (std::vector<std::string>{"bare_board.png"}));
  ASSERT_EQ(c.views.size(), 3u);
  EXPECT_EQ(c.views[1].name, "view_01");
  // And when no image shows it, the error recalls what the pattern counts
  const std::vector<CalibrationImage> bare(3, images[1]);
  const std::string none = message_of([&] {
    (void)calibrate_intrinsics(bare, {9, 6}, v.target.square, three);
  });
  EXPECT_NE(none.find("found in 0 of 3 images"), std::string::npos) << none;
  EXPECT_NE(none.find("inner corners"), std::string::npos) << none;
}

TEST(IntrinsicCalibration, RejectsBadInputNamingTheValueAndTheRule) {
  const Views& v = pinhole_views();
  const std::vector<CalibrationImage> five(v.images.begin(), v.images.begin() + 5);
  // Images of differing sizes, named
  std::vector<CalibrationImage> sizes = five;
  cv::resize(five[2].image, sizes[2].image, cv::Size(640, 360));
  const std::string m = message_of([&] { (void)calibrate_intrinsics(sizes, {9, 6}, 0.025); });
  EXPECT_NE(m.find("image view_02 is 640x360, view_00 is 1280x720"), std::string::npos) << m;
  // An empty image, named
  std::vector<CalibrationImage> empty = five;
  empty[3].image = cv::Mat();
  EXPECT_NE(message_of([&] {
              (void)calibrate_intrinsics(empty, {9, 6}, 0.025);
            }).find("image view_03 is empty"),
            std::string::npos);
  // Pattern, square and minimum out of range: ConfigError with the value
  EXPECT_THROW((void)calibrate_intrinsics(five, {1, 6}, 0.025), ConfigError);
  EXPECT_NE(message_of([&] {
              (void)calibrate_intrinsics(five, {9, 6}, 0.0);
            }).find("square 0 m must be in (0, 1]"),
            std::string::npos);
  IntrinsicsOptions two;
  two.min_images = 2;
  EXPECT_THROW((void)calibrate_intrinsics(five, {9, 6}, 0.025, two), ConfigError);
  EXPECT_THROW((void)calibrate_intrinsics({}, {9, 6}, 0.025), Error);
  // Pattern text
  EXPECT_EQ(parse_pattern("9x6").cols, 9);
  EXPECT_EQ(parse_pattern("9x6").rows, 6);
  EXPECT_EQ(parse_pattern("7X5").cols, 7);
  for (const std::string bad : {"9", "x6", "9x", "9x6x2", "nine", "-9x6", "9 x 6"}) {
    EXPECT_NE(message_of([&] { (void)parse_pattern(bad); }).find("'" + bad + "'"),
              std::string::npos)
        << bad;
  }
  EXPECT_NE(message_of([&] { (void)parse_pattern("9x1"); }).find("9x1"), std::string::npos);
  EXPECT_NE(message_of([&] { (void)parse_pattern("9x1"); }).find("2..64"), std::string::npos);
}

TEST(IntrinsicCalibration, SavesAndLoadsAsYaml) {
  const Views& v = pinhole_views();
  const std::vector<CalibrationImage> five(v.images.begin(), v.images.begin() + 5);
  const IntrinsicsCalibration c = calibrate_intrinsics(five, {9, 6}, v.target.square);
  const test::TempDir tmp;
  const std::filesystem::path dir_path(tmp.path());
  // Given a saved calibration, when loading it, then the intrinsics come back to the bit
  save_intrinsics(dir_path / "intrinsics.yaml", c);
  const Intrinsics back = load_intrinsics(dir_path / "intrinsics.yaml");
  EXPECT_EQ(back.width, c.intrinsics.width);
  EXPECT_EQ(back.height, c.intrinsics.height);
  EXPECT_EQ(back.fx, c.intrinsics.fx);
  EXPECT_EQ(back.fy, c.intrinsics.fy);
  EXPECT_EQ(back.cx, c.intrinsics.cx);
  EXPECT_EQ(back.cy, c.intrinsics.cy);
  EXPECT_EQ(back.distortion, c.intrinsics.distortion);
  // And the file records the views and their errors
  const std::string text = [&] {
    std::ifstream in(dir_path / "intrinsics.yaml");
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  EXPECT_NE(text.find("image: view_04"), std::string::npos) << text;
  EXPECT_NE(text.find("pattern: [9, 6]"), std::string::npos) << text;
  // And an extrinsic calibration file's intrinsics load too (the shared map)
  Calibration extrinsic;
  extrinsic.intrinsics = c.intrinsics;
  save_calibration(dir_path / "calibration.yaml", extrinsic);
  EXPECT_EQ(load_intrinsics(dir_path / "calibration.yaml").fx, c.intrinsics.fx);
  EXPECT_EQ(load_calibration(dir_path / "calibration.yaml").intrinsics.cy, c.intrinsics.cy);
  // And a bad field is named with the file
  std::ofstream(dir_path / "bad.yaml") << "intrinsics: {width: 1280, height: 720, fx: 900, fy: "
                                          "900, cx: 640, distortion: [0, 0, 0, 0, 0]}\n";
  const std::string m = message_of([&] { (void)load_intrinsics(dir_path / "bad.yaml"); });
  EXPECT_NE(m.find("bad.yaml: intrinsics.cy: missing"), std::string::npos) << m;
  // A side beyond any image (and beyond int, which the fuzzer found) or not whole is named
  for (const char* width : {"333333333333333333640", "20000", "1280.5", "0", ".nan"}) {
    const std::string wide = message_of([&] {
      (void)parse_intrinsics_file(std::string("intrinsics: {width: ") + width +
                                      ", height: 720, fx: 900, fy: 900, cx: 640, cy: 360}\n",
                                  "wide.yaml");
    });
    EXPECT_NE(wide.find("intrinsics.width: "), std::string::npos) << width << ": " << wide;
    EXPECT_NE(wide.find("is not a whole number of pixels in 1..16384"), std::string::npos)
        << width << ": " << wide;
  }
  // A distortion coefficient that is not a finite number is named by its index
  const std::string nan_k2 = message_of([&] {
    (void)parse_intrinsics_file(
        "intrinsics: {width: 1280, height: 720, fx: 900, fy: 900, cx: "
        "640, cy: 360, distortion: [0.1, .nan, 0, 0, 0]}\n",
        "nan.yaml");
  });
  EXPECT_EQ(nan_k2, "nan.yaml: intrinsics.distortion[1]: nan is not a finite number");
  // A principal point off the image (the rules of camera::validate)
  const std::string off = message_of([&] {
    (void)parse_intrinsics_file(
        "intrinsics: {width: 1280, height: 720, fx: 900, fy: 900, cx: 1500, cy: 360}\n",
        "off.yaml");
  });
  EXPECT_EQ(off, "off.yaml: intrinsics.cx: 1500 is not inside the image's width");
  std::ofstream(dir_path / "none.yaml") << "camera: {}\n";
  EXPECT_THROW((void)load_intrinsics(dir_path / "none.yaml"), ConfigError);
  EXPECT_THROW((void)load_intrinsics(dir_path / "missing.yaml"), ConfigError);
}

TEST(IntrinsicCalibration, ReadsRecordedViewsFromAFolderInNameOrder) {
  const test::TempDir tmp;
  const std::filesystem::path dir_path(tmp.path());
  // Given three views recorded as armlab-hil --render-checkerboards writes them
  hil::Checkerboard target;
  const hil::CameraConfig camera = test::noisy_camera_config();
  const auto poses =
      hil::record_checkerboard_views(dir_path / "views", camera, test::twin_board(), target, 3, 5);
  ASSERT_EQ(poses.size(), 3u);
  // When reading the folder
  const std::vector<CalibrationImage> images = load_calibration_images(dir_path / "views");
  // Then it holds the colour frames only, in order, and each shows the whole pattern
  ASSERT_EQ(images.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(images[k].name, hil::frame_basename(k) + "_colour.png");
    EXPECT_EQ(images[k].image.type(), CV_8UC3);
    const auto corners = find_checkerboard(images[k].image, {9, 6});
    ASSERT_TRUE(corners.has_value()) << images[k].name;
    // And the truth JSON carries the pose and the corners' pixels the detector agrees with
    std::ifstream in(dir_path / "views" / (hil::frame_basename(k) + ".json"));
    const nlohmann::json j = nlohmann::json::parse(in);
    const auto& px = j.at("checkerboard").at("corners_px");
    ASSERT_EQ(px.size(), 54u);
    const cv::Point2d first(px[0][0].get<double>(), px[0][1].get<double>());
    const cv::Point2d last(px[53][0].get<double>(), px[53][1].get<double>());
    const double d = std::min(cv::norm(cv::Point2d((*corners)[0]) - first),
                              cv::norm(cv::Point2d((*corners)[0]) - last));
    EXPECT_LT(d, 0.5) << images[k].name << ": first corner " << d << " px from the truth";
    EXPECT_EQ(j.at("checkerboard").at("inner_cols").get<int>(), 9);
  }
  // And a folder of plain images is read in name order, decoding each
  std::filesystem::create_directories(dir_path / "plain");
  ASSERT_TRUE(cv::imwrite((dir_path / "plain" / "b.png").string(), images[1].image));
  ASSERT_TRUE(cv::imwrite((dir_path / "plain" / "a.jpg").string(), images[0].image));
  std::ofstream(dir_path / "plain" / "notes.txt") << "not an image\n";
  const std::vector<CalibrationImage> plain = load_calibration_images(dir_path / "plain");
  ASSERT_EQ(plain.size(), 2u);
  EXPECT_EQ(plain[0].name, "a.jpg");
  EXPECT_EQ(plain[1].name, "b.png");
  // And a file that does not decode, an empty folder and a missing one are errors naming them
  std::ofstream(dir_path / "plain" / "c.png") << "not a png\n";
  EXPECT_NE(message_of([&] { (void)load_calibration_images(dir_path / "plain"); }).find("c.png"),
            std::string::npos);
  std::filesystem::create_directories(dir_path / "empty");
  EXPECT_THROW((void)load_calibration_images(dir_path / "empty"), ConfigError);
  EXPECT_NE(message_of([&] {
              (void)load_calibration_images(dir_path / "nowhere");
            }).find("nowhere is not a folder"),
            std::string::npos);
}

}  // namespace
}  // namespace armlab::host::vision
