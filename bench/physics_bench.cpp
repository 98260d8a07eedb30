// Wall time per step of the physics twin (armlab::hil_world: MuJoCo) with the arm held by
// its servos' drives and 6, 12 or 20 blocks resting on the board, in rows of cubes with
// every third one on another, and how many times real time that runs.
#include <benchmark/benchmark.h>

#include "armlab/hil/physics/physics_world.hpp"
#include "physics/physics_fixture.hpp"

namespace {

using armlab::hil::Block;
using namespace armlab::hil::physics;

// `count` cubes on the board in front of the arm, 25 and 38 mm alternately, every third
// one set on the block before it.
std::vector<Block> scene(std::size_t count) {
  std::vector<Block> out;
  double x = -0.25, y = 0.15;
  for (std::size_t i = 0; i < count; ++i) {
    const double edge = i % 2 == 0 ? 0.025 : 0.038;
    if (i % 3 == 2 && !out.empty()) {
      const Eigen::Vector3d below = out.back().pose.translation();
      const double top = below.z() + out.back().size / 2;
      out.push_back(test::cube_at({below.x(), below.y(), top + edge / 2}, edge));
      continue;
    }
    out.push_back(test::cube_at({x, y, edge / 2}, edge));
    x += 0.08;
    if (x > 0.25) x = -0.25, y += 0.08;
  }
  return out;
}

void BM_PhysicsStep(benchmark::State& state) {
  const test::Arm arm = test::shipped_arm();
  PhysicsWorld world(arm.config, arm.dynamics, scene(static_cast<std::size_t>(state.range(0))));
  test::ServoRig rig(arm, {0.0, -0.5, 0.5, 0.3, 0.0, 0.0});
  rig.run(world, 1.0);  // settled: the blocks at rest on the board and one another
  const double dt = world.timestep();
  for (auto _ : state) rig.step(world, dt);
  state.counters["sim_x_realtime"] =
      benchmark::Counter(dt * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["contacts"] = static_cast<double>(world.contacts().size());
}
BENCHMARK(BM_PhysicsStep)->Arg(6)->Arg(12)->Arg(20)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
