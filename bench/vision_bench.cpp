// Milliseconds per 1280x720 twin frame (noise on), single-threaded: libapriltag's
// tagStandard41h12 detection over the whole frame at full resolution and with quad_decimate
// 2, the same in the windows where the calibration expects the board's tags (the drift
// check), the PnP solve from four tags, the whole extrinsic calibration (detection + solve),
// block detection on a seeded random scene of 8 cubes with a stack and touching neighbours,
// without and with the arm mask (the arm in its sleep pose, rendered and masked), and one
// frame's perception (expected tags + blocks, BM_Perception: the 33 ms budget of a frame).
//
// Single-threaded means OpenCV's too: main() calls cv::setNumThreads(1) before any benchmark
// runs, so that cvtColor, morphology, connected components and k-means inside the detector do
// not spread over a thread pool and flatter the figure (libapriltag runs one thread as
// TagDetector's default). The counter opencv_threads shows what OpenCV reports.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>

#include "armlab/common/arm_config.hpp"
#include "armlab/hil/camera.hpp"
#include "armlab/hil/scene.hpp"
#include "armlab/hil/world.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "armlab/host/vision/detection.hpp"
#include "armlab/host/vision/frame_source.hpp"
#include "support/twin_frames.hpp"

namespace {

using armlab::host::vision::TagDetector;

struct Fixture {
  armlab::hil::Board board = armlab::hil::load_board(armlab::hil::default_board_path());
  armlab::hil::CameraConfig config =
      armlab::hil::load_camera_config(armlab::hil::default_camera_config_path());
  armlab::host::vision::Intrinsics intrinsics;
  cv::Mat colour;

  Fixture() {
    config.noise.enabled = true;
    armlab::hil::CameraRenderer renderer(config, board);
    armlab::hil::Frame f;
    renderer.render({}, {}, 0, f);
    const armlab::host::vision::FrameData data = armlab::test::to_frame_data(f, config);
    colour = data.colour;
    intrinsics = data.intrinsics;
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

void BM_TagDetection(benchmark::State& state) {
  const Fixture& f = fixture();
  const TagDetector detector;
  for (auto _ : state) benchmark::DoNotOptimize(detector.detect(f.colour));
}
BENCHMARK(BM_TagDetection)->Unit(benchmark::kMillisecond);

void BM_PnPFromFourTags(benchmark::State& state) {
  const Fixture& f = fixture();
  const TagDetector detector;
  const auto tags = detector.detect(f.colour);
  for (auto _ : state)
    benchmark::DoNotOptimize(
        armlab::host::vision::calibrate_extrinsics(tags, f.board, f.intrinsics));
}
BENCHMARK(BM_PnPFromFourTags)->Unit(benchmark::kMillisecond);

void BM_Calibration(benchmark::State& state) {
  const Fixture& f = fixture();
  const TagDetector detector;
  for (auto _ : state)
    benchmark::DoNotOptimize(
        armlab::host::vision::calibrate_extrinsics(detector, f.colour, f.board, f.intrinsics));
}
BENCHMARK(BM_Calibration)->Unit(benchmark::kMillisecond);

// libapriltag with quad_decimate 2: quads found at half resolution, edges refined at full.
void BM_TagDetectionDecimate2(benchmark::State& state) {
  const Fixture& f = fixture();
  const TagDetector detector(armlab::host::vision::TagDetectorOptions{1, 2.0F});
  for (auto _ : state) benchmark::DoNotOptimize(detector.detect(f.colour));
}
BENCHMARK(BM_TagDetectionDecimate2)->Unit(benchmark::kMillisecond);

// The drift check's detection: only the windows where the calibration expects the board's
// tags (detect_expected_tags: 2x the projected square + 20 px each side), at full resolution
// and with quad_decimate 2.
void expected_tags(benchmark::State& state, float decimate) {
  const Fixture& f = fixture();
  const TagDetector detector(armlab::host::vision::TagDetectorOptions{1, decimate});
  const auto calibration =
      armlab::host::vision::calibrate_extrinsics(detector, f.colour, f.board, f.intrinsics);
  std::size_t found = 0;
  for (auto _ : state) {
    const auto tags =
        armlab::host::vision::detect_expected_tags(detector, f.colour, calibration, f.board);
    found = tags.size();
    benchmark::DoNotOptimize(tags.data());
  }
  state.counters["tags"] = static_cast<double>(found);
}
void BM_ExpectedTags(benchmark::State& state) {
  expected_tags(state, 1.0F);
}
BENCHMARK(BM_ExpectedTags)->Unit(benchmark::kMillisecond);
void BM_ExpectedTagsDecimate2(benchmark::State& state) {
  expected_tags(state, 2.0F);
}
BENCHMARK(BM_ExpectedTagsDecimate2)->Unit(benchmark::kMillisecond);

// ---- block detection ------------------------------------------------------------------------

// Distance [m] between the footprints (squares in x, y) of two upright cubes: for convex
// polygons the least distance is reached at a corner of one of them.
double footprint_gap(const armlab::hil::Block& a, const armlab::hil::Block& b) {
  const auto gap_from = [](const armlab::hil::Block& from, const armlab::hil::Block& to) {
    const double h = from.size / 2, g = to.size / 2;
    const Eigen::Isometry3d to_inv = to.pose.inverse();
    double least = 1e9;
    for (const auto& [sx, sy] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
      const Eigen::Vector3d corner = to_inv * (from.pose * Eigen::Vector3d(sx * h, sy * h, 0));
      least = std::min(least, std::hypot(std::max(std::abs(corner.x()) - g, 0.0),
                                         std::max(std::abs(corner.y()) - g, 0.0)));
    }
    return least;
  };
  return std::min(gap_from(a, b), gap_from(b, a));
}

// A settled random scene of 8 cubes (both sizes, all colours) with at least one stack and one
// pair of touching board blocks (footprints within 1 mm): the first seed from 1 that has both.
// The camera is calibrated once from the frame's tags.
struct SceneFixture {
  armlab::ArmConfig arm = armlab::load_arm_config(armlab::default_config_path());
  armlab::hil::Board board = armlab::hil::load_board(armlab::hil::default_board_path());
  armlab::hil::CameraConfig config =
      armlab::hil::load_camera_config(armlab::hil::default_camera_config_path());
  armlab::hil::World world{arm, board};
  std::uint64_t seed = 0;
  int stacked = 0, touching = 0;
  cv::Mat colour, depth;          // the arm out of view
  cv::Mat colour_arm, depth_arm;  // the arm in its sleep pose
  armlab::host::vision::Calibration calibration;

  SceneFixture() {
    config.noise.enabled = true;
    armlab::hil::SceneSpec spec;
    spec.blocks = 8;
    spec.max_stack = 2;
    spec.stack_share = 0.3;
    spec.touch_share = 0.3;
    for (seed = 1; seed <= 200; ++seed) {
      world.load(armlab::hil::generate_scene(board, spec, seed));
      const auto truth = world.truth();
      stacked = touching = 0;
      for (std::size_t i = 0; i < truth.size(); ++i) {
        if (truth[i].level > 0) ++stacked;
        for (std::size_t k = i + 1; k < truth.size(); ++k) {
          if (truth[i].level == 0 && truth[k].level == 0 &&
              footprint_gap(truth[i].block, truth[k].block) < 1e-3)
            ++touching;
        }
      }
      if (truth.size() == 8 && stacked > 0 && touching > 0) break;
    }
    if (seed > 200) throw std::runtime_error("no seed in 1..200 gives a stack and a touching pair");
    armlab::hil::CameraRenderer renderer(config, board);
    armlab::hil::Frame f;
    renderer.render(world.blocks(), {}, seed, f);
    armlab::host::vision::FrameData data = armlab::test::to_frame_data(f, config);
    colour = data.colour;
    depth = data.depth;
    const TagDetector tags;
    calibration = armlab::host::vision::calibrate_extrinsics(tags, colour, board, data.intrinsics);
    armlab::kin::JointAngles sleep{};
    std::copy_n(arm.sleep.begin(), std::min(sleep.size(), arm.sleep.size()), sleep.begin());
    const armlab::JointConfig* gripper = arm.joint(arm.gripper.joint);
    world.step(sleep, gripper != nullptr ? gripper->upper : 0.0);  // fingers open
    renderer.render(world.blocks(),
                    armlab::hil::arm_solids(world.kinematics(), sleep, finger_inner()), seed, f);
    data = armlab::test::to_frame_data(f, config);
    colour_arm = data.colour;
    depth_arm = data.depth;
  }
  // Each pad's inner face from the tool's centre [m], as the renderer and the mask take it.
  [[nodiscard]] double finger_inner() const {
    return world.finger_offset() - arm.gripper.pad_thickness;
  }
};

SceneFixture& scene() {
  static SceneFixture s;
  return s;
}

void BM_BlockDetection(benchmark::State& state) {
  const SceneFixture& s = scene();
  const armlab::host::vision::BlockDetector detector(armlab::host::vision::detector_options(
      armlab::host::vision::load_colour_model(armlab::host::vision::default_colour_model_path()),
      s.board));
  std::size_t found = 0;
  for (auto _ : state) {
    const auto blocks = detector.detect(s.colour, s.depth, s.calibration);
    found = blocks.size();
    benchmark::DoNotOptimize(blocks.data());
  }
  state.counters["seed"] = static_cast<double>(s.seed);
  state.counters["stacked"] = s.stacked;
  state.counters["touching_pairs"] = s.touching;
  state.counters["found"] = static_cast<double>(found);
  state.counters["opencv_threads"] = cv::getNumThreads();
}
BENCHMARK(BM_BlockDetection)->Unit(benchmark::kMillisecond);

void BM_BlockDetectionArmMasked(benchmark::State& state) {
  const SceneFixture& s = scene();
  const armlab::host::vision::BlockDetector detector(armlab::host::vision::detector_options(
      armlab::host::vision::load_colour_model(armlab::host::vision::default_colour_model_path()),
      s.board));
  armlab::host::vision::ArmMask mask;
  mask.kinematics = &s.world.kinematics();
  mask.q = s.world.arm_joints();
  mask.finger_offset = s.finger_inner();
  std::size_t found = 0;
  for (auto _ : state) {
    const auto blocks = detector.detect(s.colour_arm, s.depth_arm, s.calibration, mask);
    found = blocks.size();
    benchmark::DoNotOptimize(blocks.data());
  }
  state.counters["found"] = static_cast<double>(found);
  state.counters["opencv_threads"] = cv::getNumThreads();
}
BENCHMARK(BM_BlockDetectionArmMasked)->Unit(benchmark::kMillisecond);

// One frame's perception: the board's tags where the calibration expects them (the drift
// check, full resolution) and the blocks, on the scene's frame.
void BM_Perception(benchmark::State& state) {
  const SceneFixture& s = scene();
  const TagDetector tags;
  const armlab::host::vision::BlockDetector detector(armlab::host::vision::detector_options(
      armlab::host::vision::load_colour_model(armlab::host::vision::default_colour_model_path()),
      s.board));
  std::size_t found = 0, seen = 0;
  for (auto _ : state) {
    const auto t =
        armlab::host::vision::detect_expected_tags(tags, s.colour, s.calibration, s.board);
    const auto blocks = detector.detect(s.colour, s.depth, s.calibration);
    seen = t.size();
    found = blocks.size();
    benchmark::DoNotOptimize(blocks.data());
  }
  state.counters["tags"] = static_cast<double>(seen);
  state.counters["found"] = static_cast<double>(found);
  state.counters["opencv_threads"] = cv::getNumThreads();
}
BENCHMARK(BM_Perception)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // see the file's comment
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
