// What the block detector reports for the shapes a board holds besides cubes: seeded scenes
// of the twin's camera (noise on), each with one distractor (an arch, a semicircle or a
// cylinder of 25 or 38 mm, painted in a block colour) beside a pair of touching cubes of one
// colour and size with a gap of 0..2 mm, at random yaws, under random lighting (brightness
// 0.6..1.4, 3000..6500 K). Each true object is matched to the detections whose centre lies
// within its footprint, and the test prints the confusion table (true shape x reported).
// Acceptance: no distractor reported as a cube, every cube of every pair found as a cube
// where the gap is one the twin's camera resolves (kResolvedGap and more; below it a pair of
// 25 mm cubes is reported as what it looks like, a bar, and the table shows how often).
//
// ARMLAB_SHAPE_SCENES=N sets the number of scenes (default 40); ARMLAB_SHAPE_SEED the first
// seed (default 7000). Print the table alone with
//   build/tests/armlab_unit_vision_tests --gtest_filter='ShapeConfusion.*'
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "armlab/hil/camera.hpp"
#include "armlab/hil/scene.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "armlab/host/vision/colour_model.hpp"
#include "armlab/host/vision/detection.hpp"
#include "support/twin_frames.hpp"

namespace armlab::host::vision {
namespace {

constexpr double kPi = 3.14159265358979323846;
// The narrowest gap between two 25 mm cubes whose seam the twin's camera shows (1 mm is about
// 0.9 px at 1 m): narrower, the pair is drawn all but as one 50 x 25 x 25 mm box, a bar.
constexpr double kResolvedGap = 0.00025;  // [m]

int env_int(const char* name, int fallback) {
  if (const char* n = std::getenv(name)) return std::atoi(n);
  return fallback;
}

struct ShapeRig {
  ShapeRig() : renderer(test::noisy_camera_config(), test::twin_board()) {
    hil::Frame frame;
    renderer.render({}, {}, 0, frame);
    const TagDetector tags;
    calibration = calibrate_extrinsics(tags, test::colour_of(frame), test::twin_board(),
                                       renderer.config().intrinsics);
  }
  hil::CameraRenderer renderer;
  Calibration calibration;
};

ShapeRig& shape_rig() {
  static ShapeRig r;
  return r;
}

const BlockDetector& detector() {
  static const BlockDetector d(
      detector_options(load_colour_model(default_colour_model_path()), test::twin_board()));
  return d;
}

// One scene: the distractor (blocks[0]) and the touching pair (blocks[1], blocks[2]).
std::vector<hil::Block> make_scene(std::mt19937& rng, double& gap) {
  std::uniform_real_distribution<double> u(0, 1);
  const workspace::Shape shapes[] = {workspace::Shape::kArch, workspace::Shape::kSemicircle,
                                     workspace::Shape::kCylinder};
  const auto colour = [&] { return workspace::kColours[rng() % workspace::kColours.size()]; };
  std::vector<hil::Block> out(3);
  out[0].shape = shapes[rng() % 3];
  out[0].colour = colour();
  out[0].size = rng() % 2 == 0 ? workspace::kSmallBlock : workspace::kLargeBlock;
  out[0].pose = hil::upright_pose(-0.12 + 0.04 * u(rng), 0.10 + 0.12 * u(rng),
                                  out[0].half_extents().z(), kPi * (2 * u(rng) - 1));
  const double size = rng() % 2 == 0 ? workspace::kSmallBlock : workspace::kLargeBlock;
  gap = 0.002 * u(rng);
  const double yaw = kPi * (2 * u(rng) - 1), x = 0.10 + 0.04 * u(rng), y = 0.10 + 0.12 * u(rng);
  const workspace::Colour c = colour();
  for (int k = 0; k < 2; ++k) {
    const double off = (k == 0 ? -1 : 1) * (size + gap) / 2;
    hil::Block& b = out[1 + static_cast<std::size_t>(k)];
    b.id = 1 + k;
    b.colour = c;
    b.size = size;
    b.pose = hil::upright_pose(x + off * std::cos(yaw), y + off * std::sin(yaw), size / 2, yaw);
  }
  // The bar, 50 x 25 x 25 mm lying flat: the twin has no bar shape, so it is drawn as two
  // 25 mm boxes abutting with no gap, which its renderer draws with the same pixels as one
  // box (equal paint, equal depth, no edge between them).
  const double bar_yaw = kPi * (2 * u(rng) - 1), bx = -0.02 + 0.04 * u(rng),
               by = 0.10 + 0.12 * u(rng);
  const workspace::Colour bc = colour();
  for (int k = 0; k < 2; ++k) {
    const double off = (k == 0 ? -1 : 1) * workspace::kSmallBlock / 2;
    hil::Block b;
    b.id = 3 + k;
    b.colour = bc;
    b.pose = hil::upright_pose(bx + off * std::cos(bar_yaw), by + off * std::sin(bar_yaw),
                               workspace::kSmallBlock / 2, bar_yaw);
    out.push_back(b);
  }
  return out;
}

// The detections whose top centre lies inside block `b`'s footprint (1 mm margin).
std::vector<DetectedBlock> on_block(const std::vector<DetectedBlock>& found, const hil::Block& b,
                                    Eigen::Vector3d h = Eigen::Vector3d::Zero()) {
  std::vector<DetectedBlock> out;
  if (h.isZero()) h = b.half_extents();
  for (const DetectedBlock& d : found) {
    const Eigen::Vector3d local =
        b.pose.inverse() *
        Eigen::Vector3d(d.top_centre.x(), d.top_centre.y(), b.pose.translation().z());
    if (std::abs(local.x()) < h.x() + 0.001 && std::abs(local.y()) < h.y() + 0.001)
      out.push_back(d);
  }
  return out;
}

// `truth` nullopt: a bar, which has no workspace::Shape of its own.
std::string reported(const std::vector<DetectedBlock>& ds, std::optional<workspace::Shape> truth) {
  if (ds.empty()) return "nothing";
  int cubes = 0, own = 0;
  for (const DetectedBlock& d : ds) {
    cubes += d.distractor ? 0 : 1;
    own += d.distractor && d.shape == truth ? 1 : 0;
  }
  if (cubes == 1 && ds.size() == 1) return "cube";
  if (cubes == 2 && ds.size() == 2) return "cube x2";
  if (cubes > 0) return "cube+" + std::to_string(ds.size() - 1);
  if (ds.size() == 1) return !truth ? "one non-cube" : own == 1 ? "own shape" : "other shape";
  return "several shapes";
}

struct Tally {
  std::map<std::string, std::map<std::string, int>> table;  // truth -> reported -> count
  int distractor_as_cube = 0, cubes_missed = 0, cubes = 0;
  int resolved_missed = 0;  // cubes missed in pairs whose gap is kResolvedGap or more
};

void score_scene(const std::vector<hil::Block>& blocks, const std::vector<DetectedBlock>& found,
                 double gap, Tally& t) {
  const std::vector<DetectedBlock> d = on_block(found, blocks[0]);
  const std::string r = reported(d, blocks[0].shape);
  t.table[std::string(workspace::to_string(blocks[0].shape)) +
          (blocks[0].size > 0.03 ? " 38" : " 25")][r]++;
  if (r.rfind("cube", 0) == 0) ++t.distractor_as_cube;
  // The bar: its footprint is blocks[3]'s and blocks[4]'s together.
  hil::Block bar = blocks[3];
  bar.pose.translation() = (blocks[3].pose.translation() + blocks[4].pose.translation()) / 2;
  const std::string br =
      reported(on_block(found, bar, Eigen::Vector3d(0.025, 0.0125, 0.0125)), std::nullopt);
  t.table["bar 50x25x25"][br]++;
  if (br.rfind("cube", 0) == 0) ++t.distractor_as_cube;
  int found_cubes = 0, pieces = 0;
  for (int k = 1; k <= 2; ++k) {
    const std::vector<DetectedBlock> c = on_block(found, blocks[static_cast<std::size_t>(k)]);
    pieces += static_cast<int>(c.size());
    bool cube = false;
    for (const DetectedBlock& x : c) cube = cube || !x.distractor;
    found_cubes += cube ? 1 : 0;
  }
  t.cubes += 2;
  t.cubes_missed += 2 - found_cubes;
  if (gap >= kResolvedGap) t.resolved_missed += 2 - found_cubes;
  char name[64];
  std::snprintf(name, sizeof name, "cube pair %s gap %s mm", blocks[1].size > 0.03 ? "38" : "25",
                gap < kResolvedGap ? "0-0.25"
                : gap < 0.0005     ? "0.25-0.5"
                : gap < 0.001      ? "0.5-1"
                                   : "1-2");
  const std::string rep = found_cubes == 2   ? (pieces == 2 ? "two cubes" : "two cubes+")
                          : found_cubes == 1 ? "one cube"
                          : pieces > 0       ? "other shape"
                                             : "nothing";
  t.table[name][rep]++;
}

void print_table(const Tally& t, int scenes) {
  std::printf("shape confusion over %d twin scenes (true shape x reported):\n", scenes);
  for (const auto& [truth, row] : t.table) {
    std::printf("  %-26s", truth.c_str());
    for (const auto& [rep, n] : row) std::printf("  %s %d", rep.c_str(), n);
    std::printf("\n");
  }
  std::printf(
      "distractors reported as a cube: %d; cubes missed: %d of %d (%d in pairs %.2f mm or more "
      "apart)\n",
      t.distractor_as_cube, t.cubes_missed, t.cubes, t.resolved_missed, kResolvedGap * 1e3);
}

TEST(ShapeConfusion, DistractorsBesideTouchingCubePairs) {
  // Given: seeded scenes at random yaws and lighting.
  ShapeRig& r = shape_rig();
  const hil::LightingConfig default_light = r.renderer.config().lighting;
  const int scenes = std::max(1, env_int("ARMLAB_SHAPE_SCENES", 40));
  const int seed0 = env_int("ARMLAB_SHAPE_SEED", 7000);
  Tally t;
  std::uniform_real_distribution<double> gain(0.6, 1.4), kelvin(3000, 6500);
  for (int s = 0; s < scenes; ++s) {
    std::mt19937 rng(static_cast<std::uint32_t>(seed0 + s));
    double gap = 0;
    const std::vector<hil::Block> blocks = make_scene(rng, gap);
    hil::LightingConfig light = default_light;
    light.brightness = gain(rng);
    light.colour_temperature = kelvin(rng);
    r.renderer.set_lighting(light);
    hil::Frame frame;
    r.renderer.render(blocks, {}, static_cast<std::uint64_t>(seed0 + s), frame);
    // When: the detector sees the frame.
    const std::vector<DetectedBlock> found =
        detector().detect(test::to_frame_data(frame, r.renderer.config()), r.calibration);
    score_scene(blocks, found, gap, t);
  }
  r.renderer.set_lighting(default_light);
  print_table(t, scenes);
  // Then: no distractor (the bar included) taken for a cube, and every cube found in the pairs
  // whose seam the camera can show.
  EXPECT_EQ(t.distractor_as_cube, 0);
  EXPECT_EQ(t.resolved_missed, 0);
}

}  // namespace
}  // namespace armlab::host::vision
