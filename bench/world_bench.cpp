// Microseconds per World::step, the workspace twin's physics (hil/world.hpp), which
// armlab-hil runs after every physics step of the joints (every 0.5 ms by default, so 2000
// steps a second). A seeded scene of 20 blocks (both cube sizes, some stacked 2 high and a
// few distractor shapes) and the arm's waist sweeping to and fro:
// - BM_StepClear: the tool 15 cm above the board, nothing touched (the common case);
// - BM_StepLow: the gripper sweeping low through the blocks, knocking some (the scene is
//   reloaded, outside the timing, every sweep).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/kinematics.hpp"
#include "armlab/hil/scene.hpp"
#include "armlab/hil/world.hpp"

namespace {

using armlab::hil::World;

const armlab::ArmConfig& config() {
  static const armlab::ArmConfig c =
      armlab::load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  return c;
}

const armlab::hil::Board& board() {
  static const armlab::hil::Board b =
      armlab::hil::load_board(std::string(ARMLAB_SOURCE_DIR) + "/config/board.yaml");
  return b;
}

std::vector<armlab::hil::Block> scene() {
  armlab::hil::SceneSpec spec;
  spec.blocks = 18;
  spec.distractors = 2;
  spec.max_stack = 2;
  return armlab::hil::generate_scene(board(), spec, 550);
}

// Joint angles with the tool about `height` [m] above the board, the waist at `waist`.
armlab::kin::JointAngles pose_at(const World& w, double height, double waist) {
  armlab::kin::JointAngles best{};
  double best_error = 1e9;
  for (double shoulder = -0.5; shoulder < 1.5; shoulder += 0.01) {
    armlab::kin::JointAngles q{};
    q[1] = shoulder;
    q[3] = 1.2;  // wrist pitched down
    const double error = std::abs(w.kinematics().fk_world(q).translation().z() - height);
    if (error < best_error) {
      best_error = error;
      best = q;
    }
  }
  best[0] = waist;
  return best;
}

void sweep(benchmark::State& state, double height, bool reload) {
  World w(config(), board());
  w.load(scene());
  const double open = config().joints.back().upper;
  armlab::kin::JointAngles q = pose_at(w, height, 0);
  // 1.5 rad/s at 2 kHz: 0.75 mrad a step, from -1.2 to 1.2 rad and back.
  double waist = -1.2, rate = 0.00075;
  std::uint64_t knocks = 0;
  for (auto _ : state) {
    waist += rate;
    if (std::abs(waist) > 1.2) {
      rate = -rate;
      if (reload) {
        state.PauseTiming();
        knocks += w.events().knocks;
        w.load(scene());
        state.ResumeTiming();
      }
    }
    q[0] = waist;
    w.step(q, open);
    benchmark::DoNotOptimize(w.events());
  }
  state.counters["knocks"] = static_cast<double>(knocks + w.events().knocks);
}

void BM_StepClear(benchmark::State& state) {
  sweep(state, 0.15, false);
}
void BM_StepLow(benchmark::State& state) {
  sweep(state, 0.02, true);
}

BENCHMARK(BM_StepClear)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StepLow)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
