// armlab::host::vision::BlockDetector against the workspace twin (noise model on): seeded
// random scenes from hil::generate_scene, settled by hil::World, rendered by
// hil::CameraRenderer, calibrated from the board's tags, detected and compared with the
// truth: every visible block (a cube with nothing on it) found once, no false blocks, colour,
// size class and stack level right, top-centre error under 3 mm, yaw error under 3 degrees
// modulo 90. Blocks covered by another are not visible from above and are not expected.
//
// ARMLAB_DETECTION_SCENES=N sets the number of scenes per test (default 10);
// ARMLAB_DETECTION_DUMP=DIR writes, for every block that fails, the annotated frame around it
// (DIR/<seed>_block<id>.png, 4x enlarged), to look at what went wrong.
#include "armlab/host/vision/detection.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <set>
#include <string>
#include <utility>

#include "armlab/common/arm_config.hpp"
#include "armlab/hil/camera.hpp"
#include "armlab/hil/scene.hpp"
#include "armlab/hil/world.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "armlab/host/vision/colour_model.hpp"
#include "support/blocks.hpp"
#include "support/twin_frames.hpp"

namespace armlab::host::vision {
namespace {

constexpr double kPi = 3.14159265358979323846;

const workspace::Board& board() {
  return test::twin_board();
}

const ArmConfig& arm_config() {
  static const ArmConfig c = load_arm_config(default_config_path());
  return c;
}

hil::CameraConfig noisy_config() {
  return test::noisy_camera_config();
}

using test::colour_of;
using test::depth_of;

int scene_count() {
  if (const char* n = std::getenv("ARMLAB_DETECTION_SCENES")) return std::max(1, std::atoi(n));
  return 10;
}

double fold_quarter(double a) {
  const double q = kPi / 2;
  a = std::fmod(a + kPi / 4, q);
  if (a < 0) a += q;
  return a - kPi / 4;
}

// The twin camera at its default mount, calibrated once from the tags of an empty board.
struct Rig {
  Rig() : renderer(noisy_config(), board()) {
    hil::Frame frame;
    renderer.render({}, {}, 0, frame);
    const TagDetector tags;
    calibration =
        calibrate_extrinsics(tags, colour_of(frame), board(), renderer.config().intrinsics);
  }
  hil::CameraRenderer renderer;
  Calibration calibration;
};

Rig& rig() {
  static Rig r;
  return r;
}

struct Worst {
  double centre_mm = 0, yaw_deg = 0, ms = 0, total_ms = 0;
  int frames = 0, blocks = 0, hidden = 0;
  double outline_fit = 1, rms = 0;  // least share of a cube's outline on its sides, worst residual
  int shapes = 0;                   // other shapes in full view, their shape and pose judged
  double shape_centre_mm = 0, shape_yaw_deg = 0;
};

// Share of a block's top face in the camera's view: a 9 x 9 grid of points on the face
// (1.5 mm inside its edges) projected into the noise-free depth frame, each visible when the
// depth there is the point's own to 3 mm.
constexpr double kMinVisible = 0.5;
double visible_share(const hil::CameraRenderer& renderer, const cv::Mat& clean_depth_mm,
                     const hil::Block& block) {
  const Eigen::Vector3d h = block.half_extents();
  int in_view = 0, total = 0;
  for (int i = 0; i < 9; ++i) {
    for (int j = 0; j < 9; ++j) {
      const Eigen::Vector3d local((h.x() - 0.0015) * (i / 4.0 - 1),
                                  (h.y() - 0.0015) * (j / 4.0 - 1), h.z());
      const Eigen::Vector3d w = block.pose * local;
      ++total;
      const auto px = renderer.project(w);
      if (!px) continue;
      const int c = static_cast<int>(std::lround(px->x())),
                r = static_cast<int>(std::lround(px->y()));
      if (c < 0 || r < 0 || c >= clean_depth_mm.cols || r >= clean_depth_mm.rows) continue;
      const double z = (renderer.camera_from_world() * w).z();
      if (std::abs(clean_depth_mm.at<std::uint16_t>(r, c) * 1e-3 - z) < 0.003) ++in_view;
    }
  }
  return static_cast<double>(in_view) / total;
}

enum class Lighting : std::uint8_t { kDefault, kRandom };

// The shipped colour model (config/vision.yaml).
const ColourModel& shipped_colours() {
  static const ColourModel m = load_colour_model(default_colour_model_path());
  return m;
}

const BlockDetector& shipped_detector() {
  static const BlockDetector d(detector_options(shipped_colours(), board()));
  return d;
}

// One seeded scene as the camera sees it: the truth, the light, the noisy frame and a
// noise-free depth frame (for which blocks the camera can see).
struct SceneFrame {
  std::vector<hil::BlockTruth> truth;
  hil::LightingConfig light;
  cv::Mat colour, depth, clean_depth;
};

SceneFrame render_scene(const hil::SceneSpec& spec, std::uint64_t seed, Lighting lighting,
                        const hil::LightingConfig& default_light) {
  Rig& r = rig();
  std::uniform_real_distribution<double> gain(0.6, 1.4), kelvin(3000, 6500);
  hil::World world(arm_config(), board());
  world.load(hil::generate_scene(board(), spec, seed));
  SceneFrame out;
  out.truth = world.truth();
  out.light = default_light;
  if (lighting == Lighting::kRandom) {
    std::mt19937 rng(static_cast<std::uint32_t>(seed));  // the scene's light from its seed
    out.light.brightness = gain(rng);
    out.light.colour_temperature = kelvin(rng);
  }
  r.renderer.set_lighting(out.light);
  hil::NoiseConfig noise = r.renderer.config().noise;
  const hil::NoiseConfig noise_on = noise;
  noise.enabled = false;
  r.renderer.set_noise(noise);
  hil::Frame frame;
  r.renderer.render(world.blocks(), {}, seed, frame);
  out.clean_depth = depth_of(frame);
  r.renderer.set_noise(noise_on);
  r.renderer.render(world.blocks(), {}, seed, frame);
  out.colour = colour_of(frame);
  out.depth = depth_of(frame);
  return out;
}

// The detections checked against one scene's truth: every visible cube found once with the
// right colour, size class, level, centre and yaw; distractors flagged; no false blocks.
class SceneScore {
 public:
  SceneScore(const SceneFrame& scene, const std::vector<DetectedBlock>& found, std::string where,
             Worst& worst)
      : scene_(scene),
        found_(found),
        where_(std::move(where)),
        worst_(worst),
        used_(found.size(), 0) {}

  // Block ids (-1: a false detection) and top centres of the failures.
  std::vector<std::pair<int, Eigen::Vector3d>> check() {
    std::set<int> supports;
    for (const hil::BlockTruth& bt : scene_.truth)
      if (bt.support >= 0) supports.insert(bt.support);
    for (const hil::BlockTruth& bt : scene_.truth) {
      if (bt.held || bt.off_board || bt.level < 0) continue;
      if (supports.count(bt.block.id) != 0) continue;  // covered: not visible from above
      check_block(bt);
    }
    check_detections();
    return failed_;
  }

 private:
  // The nearest detection in x, y and its distance [m]; -1 when none.
  std::pair<int, double> nearest(const Eigen::Vector3d& top) const {
    int best = -1;
    double best_d = 1e9;
    for (std::size_t i = 0; i < found_.size(); ++i) {
      const double d = (found_[i].top_centre.head<2>() - top.head<2>()).norm();
      if (d < best_d) {
        best_d = d;
        best = static_cast<int>(i);
      }
    }
    return {best, best_d};
  }

  void check_block(const hil::BlockTruth& bt) {
    const Eigen::Vector3d top = bt.block.pose * Eigen::Vector3d(0, 0, bt.block.half_extents().z());
    // A block whose top face is less than half in view (behind a taller neighbour, in
    // perspective) cannot be required; found, it is matched and not judged.
    const double seen = visible_share(rig().renderer, scene_.clean_depth, bt.block);
    const auto [best, best_d] = nearest(top);
    const bool cube = bt.block.shape == hil::Shape::kCube;
    if (seen < kMinVisible) {
      if (best >= 0 && best_d <= 0.010) ++used_[static_cast<std::size_t>(best)];
      ++worst_.hidden;
      return;
    }
    if (best < 0 || best_d > 0.010) {
      if (cube)
        ADD_FAILURE() << where_ << ": block " << bt.block.id << " ("
                      << hil::to_string(bt.block.colour) << ", " << bt.block.size * 1e3
                      << " mm, level " << bt.level << ") at (" << top.x() << ", " << top.y()
                      << "), " << seen * 100 << " % of its top in view, not found";
      if (cube) failed_.emplace_back(bt.block.id, top);
      return;
    }
    const DetectedBlock& d = found_[static_cast<std::size_t>(best)];
    ++used_[static_cast<std::size_t>(best)];
    if (!cube) {
      EXPECT_TRUE(d.distractor) << where_ << ": " << hil::to_string(bt.block.shape) << " block "
                                << bt.block.id << " not flagged as a distractor";
      if (!d.distractor || (!d.occluded && !check_shape(bt, d, top)))
        failed_.emplace_back(bt.block.id, top);
      return;
    }
    if (!check_cube(bt, d, top)) failed_.emplace_back(bt.block.id, top);
  }

  // A shape in full view: which it is, its top's centre, its yaw (detection.hpp: an arch's
  // modulo a half turn, a semicircle's whole, its curve side included).
  bool check_shape(const hil::BlockTruth& bt, const DetectedBlock& d, const Eigen::Vector3d& top) {
    ++worst_.shapes;
    const std::string what = where_ + ": " + std::string(hil::to_string(bt.block.shape)) +
                             " block " + std::to_string(bt.block.id);
    EXPECT_EQ(d.shape, bt.block.shape) << what << " told as a " << workspace::to_string(d.shape)
                                       << " (fill " << d.fill << ", aspect " << d.aspect << ")";
    const double err_mm = (d.top_centre.head<2>() - top.head<2>()).norm() * 1e3;
    const Eigen::Matrix3d rot = bt.block.pose.linear();
    const double truth = std::atan2(rot(1, 0), rot(0, 0));
    const double period = bt.block.shape == hil::Shape::kSemicircle ? 2 * kPi : kPi;
    double yaw_err = std::fmod(std::abs(d.yaw - truth), period);
    yaw_err = std::min(yaw_err, period - yaw_err) * 180 / kPi;
    if (bt.block.shape == hil::Shape::kCylinder) yaw_err = 0;  // round: no yaw
    worst_.shape_centre_mm = std::max(worst_.shape_centre_mm, err_mm);
    worst_.shape_yaw_deg = std::max(worst_.shape_yaw_deg, yaw_err);
    EXPECT_LT(err_mm, 3.0) << what << " at (" << top.x() << ", " << top.y() << ")";
    EXPECT_LT(yaw_err, 5.0) << what << ": yaw " << d.yaw * 180 / kPi << " deg, truth "
                            << truth * 180 / kPi << " deg";
    return d.shape == bt.block.shape && err_mm < 3.0 && yaw_err < 5.0;
  }

  bool check_cube(const hil::BlockTruth& bt, const DetectedBlock& d, const Eigen::Vector3d& top) {
    ++worst_.blocks;
    const double err_mm = (d.top_centre - top).norm() * 1e3;
    const Eigen::Matrix3d rot = bt.block.pose.linear();
    const double yaw_true = fold_quarter(std::atan2(rot(1, 0), rot(0, 0)));
    const double yaw_err = std::abs(fold_quarter(d.yaw - yaw_true)) * 180 / kPi;
    worst_.centre_mm = std::max(worst_.centre_mm, err_mm);
    worst_.yaw_deg = std::max(worst_.yaw_deg, yaw_err);
    if (!d.occluded) worst_.outline_fit = std::min(worst_.outline_fit, d.outline_fit);
    worst_.rms = std::max(worst_.rms, d.fit_rms_mm);
    const std::string what = where_ + ": block " + std::to_string(bt.block.id);
    const workspace::BlockSize size =
        bt.block.size > 0.03 ? workspace::BlockSize::kLarge : workspace::BlockSize::kSmall;
    EXPECT_FALSE(d.distractor) << what << " flagged as a distractor (edge " << d.edge_mm
                               << " mm, fill " << d.fill << ", aspect " << d.aspect
                               << ", side residual " << d.fit_rms_mm << " mm, "
                               << (d.occluded ? "partly hidden" : "in full view") << ")";
    EXPECT_EQ(d.colour, bt.block.colour) << what;
    EXPECT_EQ(d.size, size) << what << ": edge " << d.edge_mm << " mm";
    EXPECT_EQ(d.level, bt.level) << what << ": top at " << d.top_centre.z() * 1e3 << " mm";
    EXPECT_LT(err_mm, 3.0) << what;
    EXPECT_LT(yaw_err, 3.0) << what << " at (" << top.x() << ", " << top.y() << "): yaw "
                            << d.yaw * 180 / kPi << " deg, truth " << yaw_true * 180 / kPi
                            << " deg (edge " << d.edge_mm << " mm, side residual " << d.fit_rms_mm
                            << " mm, " << (d.occluded ? "partly hidden" : "in full view") << ")";
    return !d.distractor && d.colour == bt.block.colour && d.size == size && d.level == bt.level &&
           err_mm < 3.0 && yaw_err < 3.0;
  }

  void check_detections() {
    for (std::size_t i = 0; i < found_.size(); ++i) {
      const DetectedBlock& f = found_[i];
      EXPECT_LE(used_[i], 1) << where_ << ": detection " << i << " matched " << used_[i]
                             << " blocks";
      // An unmatched detection flagged as a non-block (e.g. two touching distractors seen as
      // one) is no false block.
      if (used_[i] == 0 && !f.distractor)
        ADD_FAILURE() << where_ << ": false detection " << hil::to_string(f.colour) << " at ("
                      << f.top_centre.x() << ", " << f.top_centre.y() << ", " << f.top_centre.z()
                      << "), edge " << f.edge_mm << " mm, " << f.pixels
                      << " px, outline on the sides " << f.outline_fit << ", side residual "
                      << f.fit_rms_mm << " mm, " << (f.occluded ? "partly hidden" : "in full view");
      if (used_[i] > 1 || (used_[i] == 0 && !f.distractor)) failed_.emplace_back(-1, f.top_centre);
    }
  }

  const SceneFrame& scene_;
  const std::vector<DetectedBlock>& found_;
  std::string where_;
  Worst& worst_;
  std::vector<int> used_;  // truth blocks matched per detection
  std::vector<std::pair<int, Eigen::Vector3d>> failed_;
};

// ARMLAB_DETECTION_DUMP=DIR: the annotated frame around each failure.
void dump_failures(const SceneFrame& scene, const std::vector<DetectedBlock>& found,
                   std::uint64_t seed, const std::vector<std::pair<int, Eigen::Vector3d>>& failed) {
  const char* dir = std::getenv("ARMLAB_DETECTION_DUMP");
  if (dir == nullptr || failed.empty()) return;
  const cv::Mat shown = annotate(scene.colour, found, rig().calibration);
  for (const auto& [id, at] : failed) {
    const auto px = rig().calibration.world_to_pixel(at);
    if (!px) continue;
    const cv::Rect box =
        cv::Rect(static_cast<int>(px->x) - 50, static_cast<int>(px->y) - 50, 100, 100) &
        cv::Rect(0, 0, shown.cols, shown.rows);
    cv::Mat pair, big;
    cv::hconcat(scene.colour(box), shown(box), pair);
    cv::resize(pair, big, cv::Size(), 4, 4, cv::INTER_NEAREST);
    cv::imwrite(
        std::string(dir) + "/" + std::to_string(seed) + "_block" + std::to_string(id) + ".png",
        big);
  }
}

// Renders, detects (with `detector`, the shipped model's by default) and compares `scenes`
// seeded scenes of `spec`; failures name the scene.
Worst run_scenes(const hil::SceneSpec& spec, int scenes, std::uint64_t seed0, Lighting lighting,
                 const char* name, const BlockDetector& detector = shipped_detector()) {
  Rig& r = rig();
  Worst worst;
  const hil::LightingConfig default_light = r.renderer.config().lighting;
  // ARMLAB_DETECTION_SKIP=K starts at the K-th scene (to look at one).
  const int skip =
      std::getenv("ARMLAB_DETECTION_SKIP") ? std::atoi(std::getenv("ARMLAB_DETECTION_SKIP")) : 0;
  for (int s = skip; s < skip + scenes; ++s) {
    const std::uint64_t seed = seed0 + static_cast<std::uint64_t>(s);
    const SceneFrame scene = render_scene(spec, seed, lighting, default_light);
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<DetectedBlock> found =
        detector.detect(scene.colour, scene.depth, r.calibration);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    worst.ms = std::max(worst.ms, ms);
    worst.total_ms += ms;
    ++worst.frames;
    const std::string where = std::string(name) + " scene seed " + std::to_string(seed) +
                              " (brightness " + std::to_string(scene.light.brightness) + ", " +
                              std::to_string(scene.light.colour_temperature) + " K)";
    dump_failures(scene, found, seed, SceneScore(scene, found, where, worst).check());
  }
  r.renderer.set_lighting(default_light);
  std::printf(
      "[ detection ] %s: %d scenes, %d blocks (%d more less than half in view): worst top-centre "
      "error %.2f mm, yaw %.2f deg, side residual %.2f mm, outline on the sides %.2f; detection "
      "%.1f ms mean, %.1f ms worst; %d other shapes in full view: worst centre %.2f mm, yaw "
      "%.2f deg\n",
      name, worst.frames, worst.blocks, worst.hidden, worst.centre_mm, worst.yaw_deg, worst.rms,
      worst.outline_fit, worst.total_ms / std::max(1, worst.frames), worst.ms, worst.shapes,
      worst.shape_centre_mm, worst.shape_yaw_deg);
  return worst;
}

TEST(DetectionColour, ClassifiesThePaintsAndRejectsTheBoard) {
  const BlockDetector& d = shipped_detector();
  for (const hil::Colour c : hil::kColours) {
    const auto p = hil::paint_bgr(c);
    EXPECT_EQ(d.classify(cv::Vec3b(p[0], p[1], p[2])), c) << hil::to_string(c);
  }
  const hil::CameraConfig c = noisy_config();
  EXPECT_FALSE(d.classify(cv::Vec3b(c.table_bgr[0], c.table_bgr[1], c.table_bgr[2])));
  EXPECT_FALSE(d.classify(cv::Vec3b(c.tag_white_bgr[0], c.tag_white_bgr[1], c.tag_white_bgr[2])));
  EXPECT_FALSE(d.classify(cv::Vec3b(c.tag_black_bgr[0], c.tag_black_bgr[1], c.tag_black_bgr[2])));
  EXPECT_FALSE(d.classify(cv::Vec3b(70, 72, 74)));     // the mat
  EXPECT_FALSE(d.classify(cv::Vec3b(150, 150, 150)));  // grid lines
}

TEST(DetectionScenes, SixCubesNoStacks) {
  hil::SceneSpec spec;
  spec.blocks = 6;
  spec.max_stack = 1;
  spec.touch_share = 0;
  run_scenes(spec, scene_count(), 1000, Lighting::kDefault, "six cubes");
}

TEST(DetectionScenes, LightingRange) {
  hil::SceneSpec spec;
  spec.blocks = 6;
  spec.max_stack = 1;
  spec.touch_share = 0;
  run_scenes(spec, scene_count(), 2000, Lighting::kRandom, "lighting 0.6..1.4, 3000..6500 K");
}

// The colour model learnt as armlab-host calibrate-colours learns it, from one twin frame of
// twelve cubes (a small and a large one of each colour) under one light, warm and dim, unlike
// the default the shipped model was taken at: its centres lie near the shipped ones (the white
// balance on the mat takes the light out), and it detects the lighting range's scenes as the
// shipped model does.
TEST(DetectionColourModel, LearntFromOneFrameDetectsUnderTheLightingRange) {
  Rig& r = rig();
  // Given: the frame, and the truth as the known blocks.
  std::vector<hil::Block> blocks;
  std::vector<KnownBlock> known;
  for (std::size_t i = 0; i < hil::kColours.size(); ++i) {
    for (const double size : {hil::kSmallBlock, hil::kLargeBlock}) {
      const double x = -0.30 + 0.12 * static_cast<double>(i), y = size > 0.03 ? 0.32 : 0.15;
      const double yaw = 0.25 * static_cast<double>(i);
      blocks.push_back(
          test::cube(static_cast<int>(blocks.size()) + 1, hil::kColours[i], size, x, y, yaw));
      known.push_back({hil::kColours[i], size, Eigen::Vector3d(x, y, size), yaw});
    }
  }
  const hil::LightingConfig default_light = r.renderer.config().lighting;
  hil::LightingConfig light = default_light;
  light.brightness = 0.75;
  light.colour_temperature = 3500;
  r.renderer.set_lighting(light);
  hil::Frame frame;
  r.renderer.render(blocks, {}, 11, frame);
  r.renderer.set_lighting(default_light);
  const cv::Mat colour = colour_of(frame), depth = depth_of(frame);

  // When: learnt from the top faces of the white-balanced frame.
  const cv::Mat balanced =
      white_balanced(colour, depth, r.calibration, detector_options(shipped_colours(), board()));
  const LearntModel learnt = learn_colour_model(
      top_face_samples(balanced, depth, r.calibration, known), shipped_colours());

  // Then: every colour learnt from its two tops, near the shipped centre.
  EXPECT_TRUE(learnt.kept.empty()) << learnt.kept.size() << " colours without enough pixels";
  for (const LearntColour& l : learnt.learnt) {
    const double off = hue_distance_deg(l.learnt.hue, shipped_colours()[l.colour].hue);
    std::printf(
        "[ colours   ] %-6s %4zu px (%4zu chromatic): hue %5.1f deg (shipped %5.1f, %.1f off), "
        "spread %.1f deg, tolerance %.1f deg\n",
        std::string(workspace::to_string(l.colour)).c_str(), l.samples, l.chromatic, l.learnt.hue,
        shipped_colours()[l.colour].hue, off, l.deviation, l.learnt.tolerance);
    EXPECT_GT(l.chromatic, 400u) << workspace::to_string(l.colour);
    EXPECT_LT(off, 6.0) << workspace::to_string(l.colour) << ": learnt " << l.learnt.hue
                        << " deg, shipped " << shipped_colours()[l.colour].hue << " deg";
  }
  // And: the lighting range's scenes detected with the learnt model.
  const BlockDetector detector(detector_options(learnt.model, board()));
  hil::SceneSpec spec;
  spec.blocks = 6;
  spec.max_stack = 1;
  spec.touch_share = 0;
  run_scenes(spec, scene_count(), 2000, Lighting::kRandom,
             "learnt model, lighting 0.6..1.4, 3000..6500 K", detector);
}

TEST(DetectionScenes, StacksUpToFour) {
  hil::SceneSpec spec;
  spec.blocks = 8;
  spec.max_stack = 4;
  spec.stack_share = 0.4;
  spec.touch_share = 0;
  run_scenes(spec, scene_count(), 3000, Lighting::kDefault, "stacks up to 4");
}

// Blocks pushed against each other, of one colour or of two, of one height or of two: a
// small block beside a taller one is partly hidden in perspective.
TEST(DetectionScenes, TouchingBlocks) {
  hil::SceneSpec spec;
  spec.blocks = 8;
  spec.max_stack = 1;
  spec.touch_share = 0.5;
  run_scenes(spec, scene_count(), 4000, Lighting::kDefault, "touching");
}

TEST(DetectionScenes, Distractors) {
  hil::SceneSpec spec;
  spec.blocks = 6;
  spec.max_stack = 1;
  spec.touch_share = 0;
  spec.distractors = 3;
  run_scenes(spec, scene_count(), 5000, Lighting::kDefault, "distractors");
}

// The acceptance suite: 50 scenes (ARMLAB_DETECTION_SCENES sets it too) of everything at once:
// touching blocks, stacks up to four, distractors, lighting 0.6..1.4 and 3000..6500 K.
TEST(DetectionScenes, Mixed) {
  hil::SceneSpec spec;
  spec.blocks = 8;
  spec.max_stack = 4;
  spec.stack_share = 0.3;
  spec.touch_share = 0.3;
  spec.distractors = 2;
  run_scenes(spec, std::getenv("ARMLAB_DETECTION_SCENES") ? scene_count() : 50, 6000,
             Lighting::kRandom, "mixed");
}

// A block held in the gripper above the board is the arm's, not the board's: with the arm's
// FK solids projected as a mask it is not reported, while the board's blocks still are.
// Without the mask the held block shows up as a block in the air (the mask is what hides it).
TEST(DetectionArmMask, AHeldBlockIsMaskedAndTheBoardsBlocksAreFound) {
  Rig& r = rig();
  const kin::ArmKinematics kinematics(arm_config());
  const kin::JointAngles q{0.35, 0.0, 0.0, 0.0, 0.0};
  const Eigen::Isometry3d tool = kinematics.fk_world(q);
  ASSERT_GT(tool.translation().z(), 0.06) << "the pose must hold the block clear of the board";
  // The fingers at the block's faces: each pad half the block's edge from the tool's centre.
  std::vector<hil::Block> blocks;
  const std::array<Eigen::Vector2d, 4> at{Eigen::Vector2d(-0.25, 0.15), Eigen::Vector2d(0.15, 0.20),
                                          Eigen::Vector2d(0.25, 0.40),
                                          Eigen::Vector2d(-0.30, 0.30)};
  for (std::size_t i = 0; i < at.size(); ++i)
    blocks.push_back(test::cube(static_cast<int>(i) + 1, hil::kColours[i], hil::kSmallBlock,
                                at[i].x(), at[i].y(), 0.2 * static_cast<double>(i)));
  hil::Block held;
  held.id = 9;
  held.colour = hil::Colour::kYellow;
  held.size = hil::kSmallBlock;
  held.pose = tool;
  blocks.push_back(held);
  const std::vector<kin::Solid> solids = kin::arm_solids(kinematics, q, held.size / 2);
  hil::Frame frame;
  r.renderer.render(blocks, solids, 77, frame);
  const cv::Mat colour = colour_of(frame), depth = depth_of(frame);
  const BlockDetector& detector = shipped_detector();
  const auto near_tool = [&](const std::vector<DetectedBlock>& found) {
    int n = 0;
    for (const DetectedBlock& d : found)
      if ((d.top_centre.head<2>() - tool.translation().head<2>()).norm() < 0.04) ++n;
    return n;
  };
  const std::vector<DetectedBlock> bare = detector.detect(colour, depth, r.calibration);
  EXPECT_GE(near_tool(bare), 1) << "without the mask the held block should show up";
  const std::vector<DetectedBlock> masked =
      detector.detect(colour, depth, r.calibration, ArmMask{&kinematics, q, held.size / 2});
  EXPECT_EQ(near_tool(masked), 0) << "the held block at (" << tool.translation().x() << ", "
                                  << tool.translation().y() << ", " << tool.translation().z()
                                  << ") was reported with the arm masked";
  for (std::size_t i = 0; i < at.size(); ++i) {
    int found = 0;
    for (const DetectedBlock& d : masked) {
      if ((d.top_centre.head<2>() - at[i]).norm() < 0.003 && d.colour == blocks[i].colour &&
          !d.distractor)
        ++found;
    }
    EXPECT_EQ(found, 1) << "board block " << blocks[i].id << " at (" << at[i].x() << ", "
                        << at[i].y() << ")";
  }
  EXPECT_EQ(masked.size(), at.size());
}

TEST(DetectionJson, ListsTheFields) {
  DetectedBlock b;
  b.top_centre = Eigen::Vector3d(0.1, 0.2, 0.025);
  b.yaw = 0.3;
  b.size = workspace::BlockSize::kLarge;
  b.colour = hil::Colour::kBlue;
  b.level = 1;
  b.confidence = 0.9;
  const nlohmann::json j = nlohmann::json::parse(to_json({b}));
  ASSERT_EQ(j.size(), 1u);
  EXPECT_DOUBLE_EQ(j[0]["x"].get<double>(), 0.1);
  EXPECT_DOUBLE_EQ(j[0]["y"].get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(j[0]["z"].get<double>(), 0.025);
  EXPECT_DOUBLE_EQ(j[0]["yaw"].get<double>(), 0.3);
  EXPECT_EQ(j[0]["size"], "large");
  EXPECT_EQ(j[0]["colour"], std::string(hil::to_string(hil::Colour::kBlue)));
  EXPECT_EQ(j[0]["level"], 1);
  EXPECT_EQ(j[0]["distractor"], false);
}

// Levels from the top's height: mixed stacks (larger lower) up to six, and the tall
// one-size towers of to the sky, twenty high, with the top measured 0.4 mm off (the twin's
// depth at the board's distance; two large cubes and three small ones differ by 1 mm, so
// mixed stacks cannot be told apart beyond half of that).
TEST(StackLevel, MixedStacksUpToSixAndOneSizeTowersToTwenty) {
  constexpr double s = workspace::kSmallBlock, l = workspace::kLargeBlock;
  struct Case {
    int small_below, large_below;
    double top;
  };
  const std::vector<Case> cases{{0, 0, s}, {0, 1, s}, {0, 2, s}, {2, 0, s}, {0, 0, l},
                                {0, 3, l}, {1, 3, s}, {0, 6, s}, {0, 6, l}};
  for (const Case& c : cases) {
    const double top = c.small_below * s + c.large_below * l + c.top;
    for (const double noise : {-0.0004, 0.0, 0.0004}) {
      EXPECT_EQ(stack_level(top + noise, c.top), c.small_below + c.large_below)
          << c.small_below << " small and " << c.large_below << " large under a " << c.top * 1e3
          << " mm top at " << (top + noise) * 1e3 << " mm";
    }
  }
  for (int n = 0; n < 20; ++n) {
    for (const double noise : {-0.0004, 0.0, 0.0004}) {
      const double top = (n + 1) * s + noise;
      EXPECT_EQ(stack_level(top, s), n) << "a small top at " << top * 1e3 << " mm";
    }
  }
  EXPECT_EQ(stack_level(0.004, s), 0) << "a top below its own height is on the board";
}

}  // namespace
}  // namespace armlab::host::vision
