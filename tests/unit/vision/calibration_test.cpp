// armlab::host::vision against the workspace twin's renderer (noise model on): extrinsic
// calibration from the board's AprilTags over varied camera mounts, pixel <-> world
// conversions, the YAML round trip, errors naming missing tags, the bird's-eye homography,
// and the frame sources (recorded folder, twin stream).
//
// ARMLAB_CALIBRATION_POSES=N raises the number of seeded mounts (default 20).
#include "armlab/host/vision/calibration.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <asio.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>

#include "armlab/common/error.hpp"
#include "armlab/common/framing.hpp"
#include "armlab/hil/camera.hpp"
#include "armlab/hil/recorder.hpp"
#include "armlab/hil/scene.hpp"
#include "armlab/host/vision/frame_source.hpp"
#include "camera.pb.h"
#include "support/blocks.hpp"
#include "support/process.hpp"
#include "support/twin_frames.hpp"

namespace armlab::host::vision {
namespace {

constexpr double kPi = 3.14159265358979323846;

const workspace::Board& board() {
  return test::twin_board();
}

const TagDetector& detector() {
  static const TagDetector d;
  return d;
}

hil::CameraConfig noisy_config() {
  return test::noisy_camera_config();
}

using test::colour_of;
using test::depth_of;

using test::cube;

double rotation_error_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  const Eigen::AngleAxisd d(a.linear().transpose() * b.linear());
  return std::abs(d.angle()) * 180 / kPi;
}

// ---- calibration --------------------------------------------------------------------------

TEST(Calibration, RecoversTheMountOverSeededPoses) {
  int poses = 20;
  if (const char* n = std::getenv("ARMLAB_CALIBRATION_POSES")) poses = std::max(1, std::atoi(n));
  const hil::CameraConfig base = noisy_config();
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> mm(-0.030, 0.030), roll(-3 * kPi / 180, 3 * kPi / 180);
  const Eigen::Vector3d position(0.015, 0.210, 1.000), look_at(0.000, 0.150, 0.000);
  double worst_t = 0, worst_r = 0, worst_rms = 0;
  hil::Frame frame;
  for (int i = 0; i < poses; ++i) {
    // Given a mount varied around the default one
    hil::CameraConfig c = base;
    c.noise.seed = static_cast<std::uint64_t>(i + 1);
    const Eigen::Vector3d p = position + Eigen::Vector3d(mm(rng), mm(rng), mm(rng));
    const Eigen::Vector3d l = look_at + Eigen::Vector3d(mm(rng), mm(rng), 0);
    c.world_from_camera = hil::look_at_pose(p, l, 0.025 + roll(rng));
    hil::CameraRenderer renderer(c, board());
    renderer.render({}, {}, static_cast<std::uint64_t>(i), frame);
    // When calibrating from the four tags of a noisy frame
    const Calibration cal =
        calibrate_extrinsics(detector().detect(colour_of(frame)), board(), c.intrinsics);
    // Then the pose is the renderer's within 2 mm and 0.2 deg
    const double dt =
        (cal.world_from_camera.translation() - c.world_from_camera.translation()).norm() * 1e3;
    const double dr = rotation_error_deg(cal.world_from_camera, c.world_from_camera);
    worst_t = std::max(worst_t, dt);
    worst_r = std::max(worst_r, dr);
    worst_rms = std::max(worst_rms, cal.reprojection_rms);
    EXPECT_LT(dt, 2.0) << "pose " << i << ": translation error " << dt << " mm";
    EXPECT_LT(dr, 0.2) << "pose " << i << ": rotation error " << dr << " deg";
    EXPECT_LT(cal.reprojection_rms, 0.5) << "pose " << i;
    EXPECT_EQ(cal.tags_used, (std::vector<int>{1, 2, 3, 4})) << "pose " << i;
  }
  std::printf(
      "[ calibration ] %d poses: worst translation %.3f mm, rotation %.4f deg, "
      "reprojection RMS %.3f px\n",
      poses, worst_t, worst_r, worst_rms);
}

TEST(Calibration, PixelToWorldOverTheBoardAndBlockTops) {
  // Given a calibrated default mount and a scene with blocks (none on a tag)
  const hil::CameraConfig c = noisy_config();
  hil::CameraRenderer renderer(c, board());
  const std::vector<hil::Block> blocks{
      cube(1, hil::Colour::kRed, hil::kLargeBlock, 0.10, 0.10, 0.3),
      cube(2, hil::Colour::kBlue, hil::kSmallBlock, -0.15, 0.20, -0.5),
      cube(3, hil::Colour::kGreen, hil::kLargeBlock, 0.30, 0.35, 0.1),
      cube(4, hil::Colour::kYellow, hil::kSmallBlock, 0.30, 0.35, 0.4, hil::kLargeBlock),
      cube(5, hil::Colour::kViolet, hil::kSmallBlock, -0.35, 0.00, 0.9)};
  hil::Frame frame;
  renderer.render(blocks, {}, 7, frame);
  const Calibration cal = calibrate_extrinsics(detector(), colour_of(frame), board(), c.intrinsics);
  const cv::Mat depth = depth_of(frame);
  // When converting the true pixels of known world points back with the rendered depth
  std::vector<Eigen::Vector3d> points;
  for (double x = board().x_min + 0.03; x <= board().x_max - 0.03; x += 0.05) {
    for (double y = board().y_min + 0.03; y <= board().y_max - 0.03; y += 0.05) {
      const bool near_block = std::any_of(blocks.begin(), blocks.end(), [&](const hil::Block& b) {
        return (b.pose.translation().head<2>() - Eigen::Vector2d(x, y)).norm() < 0.045;
      });
      if (!near_block) points.emplace_back(x, y, 0.0);
    }
  }
  std::size_t board_points = points.size();
  for (const hil::Block& b : blocks) {
    const bool covered = std::any_of(blocks.begin(), blocks.end(), [&](const hil::Block& o) {
      return o.pose.translation().z() > b.pose.translation().z() &&
             (o.pose.translation().head<2>() - b.pose.translation().head<2>()).norm() < 0.03;
    });
    if (covered) continue;
    const double q = b.size / 4;  // inside the top face
    for (const double dx : {-q, 0.0, q})
      for (const double dy : {-q, 0.0, q})
        points.push_back(b.pose * Eigen::Vector3d(dx, dy, 0) + Eigen::Vector3d(0, 0, b.size / 2));
  }
  double sum = 0, worst = 0;
  std::size_t used = 0;
  for (const Eigen::Vector3d& w : points) {
    const auto px = renderer.project(w);
    ASSERT_TRUE(px);
    const cv::Point2d pixel(px->x(), px->y());
    const auto d = sample_depth(depth, pixel, 2);
    if (!d) continue;
    const Eigen::Vector3d back = cal.pixel_to_world(pixel, *d);
    const double e = (back - w).norm() * 1e3;
    sum += e * e;
    worst = std::max(worst, e);
    ++used;
    // and world -> pixel agrees with the renderer's projection
    const auto again = cal.world_to_pixel(w);
    ASSERT_TRUE(again);
    EXPECT_LT(cv::norm(*again - pixel), 1.0) << "world (" << w.transpose() << ")";
  }
  ASSERT_GT(used, points.size() * 9 / 10);
  const double rms = std::sqrt(sum / static_cast<double>(used));
  std::printf(
      "[ calibration ] pixel->world over %zu points (%zu on the board): RMS %.3f mm, "
      "worst %.3f mm\n",
      used, board_points, rms, worst);
  // Then the error is under 3 mm RMS
  EXPECT_LT(rms, 3.0) << "pixel -> world RMS " << rms << " mm";
  // and the ray meets the board plane where the board point is
  for (std::size_t i = 0; i < board_points; ++i) {
    const auto px = renderer.project(points[i]);
    const auto hit = cal.pixel_to_plane(cv::Point2d(px->x(), px->y()));
    ASSERT_TRUE(hit);
    EXPECT_LT((*hit - points[i]).norm(), 0.002) << points[i].transpose();
  }
}

TEST(Calibration, HandlesLensDistortion) {
  // Given a lens with Brown-Conrady distortion
  hil::CameraConfig c = noisy_config();
  c.intrinsics.distortion = {0.08, -0.12, 0.0005, -0.0008, 0.03};
  hil::CameraRenderer renderer(c, board());
  hil::Frame frame;
  renderer.render({}, {}, 11, frame);
  // When calibrating with the known distortion
  const Calibration cal = calibrate_extrinsics(detector(), colour_of(frame), board(), c.intrinsics);
  // Then the pose and the conversions hold as without it
  const double dt =
      (cal.world_from_camera.translation() - c.world_from_camera.translation()).norm() * 1e3;
  EXPECT_LT(dt, 2.0) << "translation error " << dt << " mm";
  EXPECT_LT(rotation_error_deg(cal.world_from_camera, c.world_from_camera), 0.2);
  const cv::Mat depth = depth_of(frame);
  double sum = 0;
  int n = 0;
  for (const Eigen::Vector3d& w : {Eigen::Vector3d(-0.45, -0.15, 0), Eigen::Vector3d(0.45, 0.45, 0),
                                   Eigen::Vector3d(0.1, 0.3, 0), Eigen::Vector3d(-0.3, 0.4, 0)}) {
    const auto px = renderer.project(w);
    ASSERT_TRUE(px);
    const cv::Point2d pixel(px->x(), px->y());
    const auto again = cal.world_to_pixel(w);
    ASSERT_TRUE(again);
    EXPECT_LT(cv::norm(*again - pixel), 1.0) << "world (" << w.transpose() << ")";
    const auto d = sample_depth(depth, pixel, 2);
    if (!d) continue;
    const double e = (cal.pixel_to_world(pixel, *d) - w).norm() * 1e3;
    sum += e * e;
    ++n;
  }
  ASSERT_GT(n, 2);
  EXPECT_LT(std::sqrt(sum / n), 3.0);
}

TEST(Calibration, YamlRoundTrip) {
  Calibration c;
  c.intrinsics = noisy_config().intrinsics;
  c.intrinsics.distortion = {0.1, -0.05, 0.001, -0.002, 0.01};
  c.world_from_camera = hil::look_at_pose({0.02, 0.2, 0.98}, {0.01, 0.15, 0}, 0.03);
  c.reprojection_rms = 0.123456789;
  c.tags_used = {1, 2, 4};
  const test::TempDir tmp;
  const std::filesystem::path dir_path(tmp.path());
  const auto path = dir_path / "calibration.yaml";
  save_calibration(path, c);
  const Calibration back = load_calibration(path);
  EXPECT_EQ(back.intrinsics.width, c.intrinsics.width);
  EXPECT_EQ(back.intrinsics.height, c.intrinsics.height);
  EXPECT_DOUBLE_EQ(back.intrinsics.fx, c.intrinsics.fx);
  EXPECT_DOUBLE_EQ(back.intrinsics.cy, c.intrinsics.cy);
  for (std::size_t i = 0; i < 5; ++i)
    EXPECT_DOUBLE_EQ(back.intrinsics.distortion[i], c.intrinsics.distortion[i]);
  EXPECT_LT((back.world_from_camera.matrix() - c.world_from_camera.matrix()).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(back.reprojection_rms, c.reprojection_rms);
  EXPECT_EQ(back.tags_used, c.tags_used);
  // A bad file names the field.
  std::ofstream(dir_path / "bad.yaml") << "calibration:\n  intrinsics: {width: 1280, height: "
                                          "720, fx: 900, fy: 900, cx: 640, cy: 360}\n"
                                          "  world_from_camera: [1, 0, 0]\n";
  try {
    (void)load_calibration(dir_path / "bad.yaml");
    ADD_FAILURE() << "accepted a 3-number world_from_camera";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("world_from_camera"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)load_calibration(dir_path / "missing.yaml"), ConfigError);
}

// The message of parse_calibration's refusal, or "" when it accepts the text.
std::string calibration_error(const std::string& text) {
  try {
    (void)parse_calibration(text, "cal.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Calibration, AFileWhoseNumbersCannotBeACameraIsRefusedNamingTheField) {
  const std::string head =
      "calibration:\n  intrinsics: {width: 1280, height: 720, fx: 900, fy: 900, cx: 640, cy: "
      "360}\n";
  const std::string pose =
      "  world_from_camera: [1, 0, 0, 0.1, 0, -1, 0, 0.2, 0, 0, -1, 1, 0, 0, "
      "0, 1]\n";
  const std::string tail = "  reprojection_rms_px: 0.4\n  tags_used: [0, 1, 2, 3]\n";
  EXPECT_EQ(calibration_error(head + pose + tail), "");
  // A number that is not finite (which the rotation's check alone let through)
  EXPECT_EQ(calibration_error(head +
                              "  world_from_camera: [1, 0, 0, .nan, 0, -1, 0, 0.2, 0, 0, -1, 1, "
                              "0, 0, 0, 1]\n" +
                              tail),
            "cal.yaml: calibration.world_from_camera[3]: nan is not a finite number");
  EXPECT_EQ(calibration_error(head +
                              "  world_from_camera: [.nan, 0, 0, 0, 0, -1, 0, 0.2, 0, 0, -1, 1, "
                              "0, 0, 0, 1]\n" +
                              tail),
            "cal.yaml: calibration.world_from_camera[0]: nan is not a finite number");
  // Not a rigid transform
  EXPECT_EQ(calibration_error(head +
                              "  world_from_camera: [1, 0, 0, 0.1, 0, -1, 0, 0.2, 0, 0, -1, 1, "
                              "0, 0, 0.5, 1]\n" +
                              tail),
            "cal.yaml: calibration.world_from_camera: the last row is [0, 0, 0.5, 1], a rigid "
            "transform's is [0, 0, 0, 1]");
  // An error that cannot be one; a tag id below 0
  EXPECT_EQ(
      calibration_error(head + pose + "  reprojection_rms_px: -0.4\n"),
      "cal.yaml: calibration.reprojection_rms_px: -0.4 px is not a finite error of 0 or more");
  EXPECT_EQ(calibration_error(head + pose + "  reprojection_rms_px: .inf\n"),
            "cal.yaml: calibration.reprojection_rms_px: inf px is not a finite error of 0 or more");
  EXPECT_EQ(calibration_error(head + pose + "  reprojection_rms_px: 0.4\n  tags_used: [0, -2]\n"),
            "cal.yaml: calibration.tags_used: -2 is not a tag id (0 or more)");
}

TEST(Calibration, MissingTagsAreNamed) {
  const hil::CameraConfig c = noisy_config();
  hil::Frame frame;
  // Given tag 2 covered by a large block
  {
    hil::CameraRenderer renderer(c, board());
    const workspace::BoardTag& t2 = board().tags.at(1);
    ASSERT_EQ(t2.id, 2);
    const std::vector<hil::Block> blocks{
        cube(1, hil::Colour::kOrange, 0.09, t2.centre.x(), t2.centre.y(), 0)};
    renderer.render(blocks, {}, 3, frame);
    try {
      (void)calibrate_extrinsics(detector(), colour_of(frame), board(), c.intrinsics);
      ADD_FAILURE() << "calibrated with tag 2 covered";
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("missing tag ids: 2"), std::string::npos) << m;
      EXPECT_NE(m.find("3 of 4"), std::string::npos) << m;
    }
    // but three named tags are enough when asked for
    CalibrationOptions three;
    three.required_tags = {1, 3, 4};
    three.min_tags = 3;
    const Calibration cal =
        calibrate_extrinsics(detector(), colour_of(frame), board(), c.intrinsics, three);
    EXPECT_EQ(cal.tags_used, (std::vector<int>{1, 3, 4}));
    EXPECT_LT((cal.world_from_camera.translation() - c.world_from_camera.translation()).norm(),
              0.005);
  }
  // Given a board printed without tags 3 and 4
  {
    workspace::Board printed = board();
    printed.tags.erase(printed.tags.begin() + 2, printed.tags.end());
    hil::CameraRenderer renderer(c, printed);
    renderer.render({}, {}, 4, frame);
    try {
      (void)calibrate_extrinsics(detector(), colour_of(frame), board(), c.intrinsics);
      ADD_FAILURE() << "calibrated without tags 3 and 4";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("missing tag ids: 3, 4"), std::string::npos) << e.what();
    }
  }
}

TEST(Calibration, BirdsEyeMapsBoardPointsToTheirScale) {
  const hil::CameraConfig c = noisy_config();
  hil::CameraRenderer renderer(c, board());
  hil::Frame frame;
  renderer.render({}, {}, 0, frame);
  const Calibration cal = calibrate_extrinsics(detector(), colour_of(frame), board(), c.intrinsics);
  const BirdsEye view = birdseye(cal, board(), 1.0);
  EXPECT_EQ(view.size, cv::Size(1000, 650));
  // A board point's camera pixel maps to its bird's-eye pixel at 1 px/mm.
  for (const Eigen::Vector2d& w : {Eigen::Vector2d(-0.25, -0.025), Eigen::Vector2d(0.3, 0.4),
                                   Eigen::Vector2d(0.0, 0.15), Eigen::Vector2d(-0.45, 0.45)}) {
    const auto px = renderer.project({w.x(), w.y(), 0});
    ASSERT_TRUE(px);
    const cv::Vec3d h = view.homography * cv::Vec3d(px->x(), px->y(), 1);
    const cv::Point2d bird(h[0] / h[2], h[1] / h[2]);
    const cv::Point2d expected = view.to_pixel(w);
    EXPECT_LT(cv::norm(bird - expected), 1.0) << "world (" << w.transpose() << ")";
    EXPECT_LT((view.to_world(expected) - w).norm(), 1e-9);
  }
  // The warped image shows tag 1's centre (white paper around dark ink) where it belongs.
  const cv::Mat top = warp_birdseye(colour_of(frame), view);
  ASSERT_EQ(top.size(), view.size);
  const cv::Point2d t1 = view.to_pixel({-0.25, -0.025});
  const cv::Point2d paper = view.to_pixel({-0.25 + 0.039, -0.025});  // in the white margin
  EXPECT_GT(top.at<cv::Vec3b>(static_cast<int>(std::lround(paper.y)),
                              static_cast<int>(std::lround(paper.x)))[1],
            180)
      << "at (" << paper.x << ", " << paper.y << ") near tag 1 at (" << t1.x << ", " << t1.y << ")";
  EXPECT_THROW((void)birdseye(cal, board(), 0.0), Error);
}

// ---- frame sources ------------------------------------------------------------------------

TEST(FrameSource, FolderYieldsTheRecordedFramesInIndexOrder) {
  const hil::CameraConfig c = noisy_config();
  hil::CameraRenderer renderer(c, board());
  const std::vector<hil::Block> blocks{cube(1, hil::Colour::kRed, hil::kSmallBlock, 0.1, 0.2, 0)};
  const test::TempDir tmp;
  const std::filesystem::path dir_path(tmp.path());
  std::vector<hil::Frame> frames(3);
  for (const std::uint64_t k : {2U, 0U, 1U}) {  // written out of order
    renderer.render(blocks, {}, k, frames[k]);
    hil::FrameTruth truth;
    truth.stamp = static_cast<double>(k) / 30.0;
    hil::record_frame(dir_path, c, frames[k], truth);
  }
  FolderFrameSource source(dir_path);
  EXPECT_EQ(source.indices(), (std::vector<std::uint64_t>{0, 1, 2}));
  for (std::uint64_t k = 0; k < 3; ++k) {
    const auto f = source.next();
    ASSERT_TRUE(f);
    EXPECT_EQ(f->index, k);
    EXPECT_DOUBLE_EQ(f->stamp, static_cast<double>(k) / 30.0);
    EXPECT_EQ(f->intrinsics.width, c.intrinsics.width);
    EXPECT_DOUBLE_EQ(f->intrinsics.fx, c.intrinsics.fx);
    EXPECT_DOUBLE_EQ(f->intrinsics.cy, c.intrinsics.cy);
    ASSERT_EQ(f->colour.type(), CV_8UC3);
    ASSERT_EQ(f->depth.type(), CV_16UC1);
    EXPECT_EQ(cv::norm(f->colour, colour_of(frames[k]), cv::NORM_INF), 0.0) << "frame " << k;
    EXPECT_EQ(cv::norm(f->depth, depth_of(frames[k]), cv::NORM_INF), 0.0) << "frame " << k;
  }
  EXPECT_FALSE(source.next());
  // A missing file is named.
  std::filesystem::remove(dir_path / "frame_000001_depth.png");
  try {
    (void)source.read(1);
    ADD_FAILURE() << "read a frame without its depth image";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame_000001_depth.png"), std::string::npos) << e.what();
  }
  EXPECT_THROW(FolderFrameSource(dir_path / "nowhere"), ConfigError);
}

TEST(FrameSource, FolderGivesTheArmRecordedWithAFrame) {
  // Given a frame recorded with the arm's joints and gripper, one without (a checkerboard
  // view: no arm), and one whose joints are malformed
  const hil::CameraConfig c = noisy_config();
  hil::CameraRenderer renderer(c, board());
  const test::TempDir tmp;
  const std::filesystem::path dir_path(tmp.path());
  hil::Frame frame;
  renderer.render({}, {}, 0, frame);
  hil::FrameTruth with_arm;
  with_arm.joints = kin::JointAngles{0.1, -1.2, 1.3, 0.4, -0.5};
  with_arm.gripper = 0.25;
  with_arm.finger_offset = 0.021;
  hil::record_frame(dir_path, c, frame, with_arm);
  frame.index = 1;
  hil::record_frame(dir_path, c, frame, hil::FrameTruth{});
  frame.index = 2;
  hil::record_frame(dir_path, c, frame, with_arm);
  {
    std::ifstream in(dir_path / "frame_000002.json");
    nlohmann::json j = nlohmann::json::parse(in);
    j["joints"] = {0.1, 0.2};
    std::ofstream(dir_path / "frame_000002.json") << j.dump();
  }
  // When the folder is read
  const FolderFrameSource source(dir_path);
  const FrameData f0 = source.read(0);
  const FrameData f1 = source.read(1);
  // Then the first frame carries the arm, the second none, the third is refused by name
  ASSERT_TRUE(f0.joints);
  for (std::size_t j = 0; j < f0.joints->size(); ++j)
    EXPECT_DOUBLE_EQ((*f0.joints)[j], (*with_arm.joints)[j]) << "joint " << j;
  ASSERT_TRUE(f0.gripper);
  EXPECT_DOUBLE_EQ(*f0.gripper, 0.25);
  ASSERT_TRUE(f0.finger_offset);
  EXPECT_DOUBLE_EQ(*f0.finger_offset, 0.021);
  EXPECT_FALSE(f1.joints);
  EXPECT_FALSE(f1.gripper);
  try {
    (void)source.read(2);
    ADD_FAILURE() << "read joints of two angles";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("frame_000002.json: joints: expected 5 angles"),
              std::string::npos)
        << e.what();
  }
  // A frame that is not in the folder is named with the folder's range.
  try {
    (void)source.read(7);
    ADD_FAILURE() << "read frame 7";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("no frame 7 (frame_000007.json; 3 frames listed, "
                                         "indices 0..2)"),
              std::string::npos)
        << e.what();
  }
}

// A one-client stand-in for armlab-hil's camera port: sends a payload that is no CameraFrame,
// a frame whose image sizes disagree with its intrinsics, then one good frame.
TEST(FrameSource, TwinSkipsMalformedFramesAndDecodesGoodOnes) {
  asio::io_context io;
  asio::ip::tcp::acceptor acceptor(io, {asio::ip::make_address("127.0.0.1"), 0});
  const std::uint16_t port = acceptor.local_endpoint().port();
  const int w = 4, h = 3;
  std::thread server([&] {
    asio::ip::tcp::socket s(io);
    acceptor.accept(s);
    std::array<char, 64> sub{};
    std::error_code sub_ec;
    (void)s.read_some(asio::buffer(sub), sub_ec);
    camera::v1::CameraFrame f;
    f.set_index(41);
    f.set_stamp_ns(1'500'000'000);
    f.mutable_intrinsics()->set_width(w);
    f.mutable_intrinsics()->set_height(h);
    f.mutable_intrinsics()->set_fx(100);
    f.mutable_intrinsics()->set_fy(101);
    f.mutable_intrinsics()->set_cx(2);
    f.mutable_intrinsics()->set_cy(1);
    std::string colour(static_cast<std::size_t>(w * h * 3), '\0'), depth;
    for (std::size_t i = 0; i < colour.size(); ++i) colour[i] = static_cast<char>(i * 7);
    for (int i = 0; i < w * h; ++i) {
      const int v = 1000 + i * 300;  // [mm], little-endian
      depth.push_back(static_cast<char>(v & 0xFF));
      depth.push_back(static_cast<char>(v >> 8));
    }
    f.set_colour_bgr(colour.substr(0, 5));  // wrong size
    f.set_depth_mm(depth);
    std::string out;
    append_frame(out, "\xFF\xFF\xFF garbage");
    append_frame(out, f.SerializeAsString());
    f.set_colour_bgr(colour);
    f.set_index(42);
    append_frame(out, f.SerializeAsString());
    asio::write(s, asio::buffer(out));
    std::error_code ec;
    (void)s.read_some(asio::buffer(sub), ec);  // until the client closes
  });
  {
    TwinFrameSource source("127.0.0.1:" + std::to_string(port));
    const auto f = source.next();
    ASSERT_TRUE(f);
    EXPECT_EQ(source.malformed(), 2U);
    EXPECT_EQ(f->index, 42U);
    EXPECT_DOUBLE_EQ(f->stamp, 1.5);
    EXPECT_DOUBLE_EQ(f->intrinsics.fy, 101);
    ASSERT_EQ(f->colour.size(), cv::Size(w, h));
    EXPECT_EQ(f->colour.at<cv::Vec3b>(1, 2)[1], static_cast<std::uint8_t>((6 * 3 + 1) * 7));
    EXPECT_EQ(f->depth.at<std::uint16_t>(2, 3), 1000 + 11 * 300);
  }
  server.join();
  acceptor.close();  // nobody listens any more
  EXPECT_THROW(TwinFrameSource("127.0.0.1", port, std::chrono::milliseconds(200)), IoError);
  EXPECT_THROW(TwinFrameSource("127.0.0.1:notaport"), ConfigError);
}

}  // namespace
}  // namespace armlab::host::vision
