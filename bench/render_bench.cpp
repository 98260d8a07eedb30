// Milliseconds to render one 1280x720 colour + depth frame of the workspace twin
// (armlab::hil::CameraRenderer, config/camera.yaml and config/board.yaml): the board and its
// tags, 20 blocks (seeded: cubes of both sizes, a few cylinders, semicircles and arches, some
// stacked) and the arm reaching over the board, with the noise model on and off.
//
// BM_Render/noise:1 is the figure of issue 10 (at most 25 ms on one core). The renderer
// evaluates the board's view on its first frame; both timings leave that frame out and the
// timing pass prints it apart ("first ms": buffers and the board's view).
//
// Google Benchmark reports the mean per frame; a plain timing pass afterwards prints the
// median and p90 per frame (--frames N, default 60) for scripts/bench.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/kinematics.hpp"
#include "armlab/hil/camera.hpp"
#include "armlab/hil/scene.hpp"

namespace {

using armlab::hil::Block;
using armlab::hil::CameraRenderer;
using armlab::hil::Frame;
using armlab::hil::Solid;

struct Scene {
  std::vector<Block> blocks;
  std::vector<Solid> arm;
};

const Scene& scene() {
  static const Scene s = [] {
    Scene out;
    std::mt19937 rng(550);
    std::uniform_real_distribution<double> x(-0.4, 0.4), y(0.08, 0.42), yaw(-3.14, 3.14);
    std::uniform_int_distribution<int> colour(0, 5);
    for (int i = 0; i < 20; ++i) {
      Block b;
      b.id = i + 1;
      b.colour = armlab::hil::kColours[static_cast<std::size_t>(colour(rng))];
      b.size = i % 2 == 0 ? armlab::hil::kLargeBlock : armlab::hil::kSmallBlock;
      b.shape = i % 7 == 3   ? armlab::hil::Shape::kCylinder
                : i % 7 == 5 ? armlab::hil::Shape::kSemicircle
                : i % 9 == 8 ? armlab::hil::Shape::kArch
                             : armlab::hil::Shape::kCube;
      double z = 0;
      if (i % 5 == 4 && !out.blocks.empty()) {  // stacked on the previous block
        const Block& under = out.blocks.back();
        b.pose = under.pose;
        z = under.pose.translation().z() + under.height() / 2;
      } else {
        b.pose = Eigen::Isometry3d::Identity();
        b.pose.translation() = Eigen::Vector3d(x(rng), y(rng), 0);
      }
      b.pose.linear() = Eigen::AngleAxisd(yaw(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
      b.pose.translation().z() = z + b.height() / 2;
      out.blocks.push_back(b);
    }
    const armlab::kin::ArmKinematics k(armlab::load_arm_config(armlab::default_config_path()));
    out.arm = armlab::hil::arm_solids(k, {0.35, 0.25, 0.1, 1.1, 0.2}, 0.025);
    return out;
  }();
  return s;
}

CameraRenderer make_renderer(bool noise) {
  armlab::hil::CameraConfig c =
      armlab::hil::load_camera_config(armlab::hil::default_camera_config_path());
  c.noise.enabled = noise;
  return CameraRenderer(c, armlab::hil::load_board(armlab::hil::default_board_path()));
}

void BM_Render(benchmark::State& state) {
  CameraRenderer r = make_renderer(state.range(0) != 0);
  Frame f;
  r.render(scene().blocks, scene().arm, 0, f);  // the first frame: buffers, the board's view
  std::uint64_t k = 1;
  for (auto _ : state) {
    r.render(scene().blocks, scene().arm, k++, f);
    benchmark::DoNotOptimize(f.bgr.data());
    benchmark::DoNotOptimize(f.depth_mm.data());
  }
  state.SetLabel(std::to_string(f.width) + "x" + std::to_string(f.height) + ", " +
                 std::to_string(scene().blocks.size()) + " blocks + arm");
}
BENCHMARK(BM_Render)->ArgName("noise")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void timing_pass(int frames) {
  std::printf("\n%-10s %8s %10s %10s %10s %10s\n", "noise", "frames", "median ms", "p90 ms", "fps",
              "first ms");
  using Ms = std::chrono::duration<double, std::milli>;
  for (const bool noise : {false, true}) {
    CameraRenderer r = make_renderer(noise);
    Frame f;
    const auto first = std::chrono::steady_clock::now();
    r.render(scene().blocks, scene().arm, 0, f);  // warm up: buffers, the board's view
    const double first_ms = Ms(std::chrono::steady_clock::now() - first).count();
    std::vector<double> ms;
    for (int k = 0; k < frames; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      r.render(scene().blocks, scene().arm, static_cast<std::uint64_t>(k + 1), f);
      ms.push_back(Ms(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(ms.begin(), ms.end());
    const double median = ms[ms.size() / 2], p90 = ms[ms.size() * 9 / 10];
    std::printf("%-10s %8d %10.2f %10.2f %10.1f %10.2f\n", noise ? "on" : "off", frames, median,
                p90, 1000.0 / median, first_ms);
  }
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 60;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--frames") == 0 && i + 1 < argc) {
      frames = std::max(1, std::atoi(argv[++i]));
    } else {
      args.push_back(argv[i]);
    }
  }
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  timing_pass(frames);
  return 0;
}
