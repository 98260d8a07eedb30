// Planning time of a full pick-and-place (armlab::host::PickPlacePlanner: lift, approach,
// descent and lift lines with IK at 1 mm steps, jerk-limited time parameterisation of every
// step, transit height checks) from the home pose, over seeded random pick and place points
// on the board (cubes of 25 mm, yaws in -45..45 degrees). The parts alone next to it: one
// joint move (JointPlanner) and one 100 mm vertical line (CartesianPlanner).
#include <benchmark/benchmark.h>

#include <random>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/error.hpp"
#include "armlab/host/motion/ik.hpp"
#include "armlab/host/motion/pick_place.hpp"
#include "armlab/host/motion/planner.hpp"

namespace {

using armlab::kin::JointAngles;

const armlab::ArmConfig& config() {
  static const armlab::ArmConfig c =
      armlab::load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  return c;
}

JointAngles home() {
  JointAngles q{};
  for (std::size_t j = 0; j < q.size(); ++j) q[j] = config().home[j];
  return q;
}

struct Task {
  armlab::host::PickTarget pick;
  armlab::host::PlaceTarget place;
};

// Board points a straight-down grasp reaches (150..330 mm from the base, in front of it).
const std::vector<Task>& tasks() {
  static const std::vector<Task> set = [] {
    const armlab::host::PickPlacePlanner planner(config());
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> r(0.15, 0.33), a(0.35, 2.79), yaw(-0.785, 0.785);
    std::vector<Task> out;
    while (out.size() < 64) {
      Task t;
      const double r1 = r(rng), a1 = a(rng), r2 = r(rng), a2 = a(rng);
      t.pick.top_centre = {r1 * std::cos(a1), r1 * std::sin(a1), 0.025};
      t.pick.yaw = yaw(rng);
      t.place.surface = {r2 * std::cos(a2), r2 * std::sin(a2), 0.0};
      t.place.yaw = yaw(rng);
      try {
        (void)planner.pick_and_place(home(), t.pick, t.place);
        out.push_back(t);
      } catch (const armlab::Error&) {
      }
    }
    return out;
  }();
  return set;
}

void BM_PickAndPlacePlan(benchmark::State& state) {
  const armlab::host::PickPlacePlanner planner(config());
  const auto& set = tasks();
  std::size_t i = 0;
  double steps = 0, motion = 0;
  for (auto _ : state) {
    const Task& t = set[i];
    i = (i + 1) % set.size();
    auto plan = planner.pick_and_place(home(), t.pick, t.place);
    steps += static_cast<double>(plan.steps.size());
    motion += plan.motion_time;
    benchmark::DoNotOptimize(plan);
  }
  state.counters["steps"] = benchmark::Counter(steps, benchmark::Counter::kAvgIterations);
  state.counters["motion_s"] = benchmark::Counter(motion, benchmark::Counter::kAvgIterations);
}

void BM_JointMove(benchmark::State& state) {
  const armlab::host::JointPlanner planner(config());
  const std::vector<double> from{0, 0, 0, 0, 0}, to{1.2, 0.4, -0.3, 0.9, -0.5};
  for (auto _ : state) {
    auto m = planner.plan({from, to});
    benchmark::DoNotOptimize(m);
  }
}

void BM_VerticalLine100mm(benchmark::State& state) {
  const armlab::host::CartesianPlanner planner(config());
  const armlab::host::InverseKinematics ik(config());
  armlab::host::IkTarget above;
  above.position = {0.25, 0.05, 0.12};
  above.pitch = armlab::kPi / 2;
  const JointAngles q = ik.solve(above, home()).solutions.front().q;
  armlab::host::IkTarget below = above;
  below.position.z() = 0.02;
  const std::vector<double> from(q.begin(), q.end());
  for (auto _ : state) {
    auto m = planner.line(from, below);
    benchmark::DoNotOptimize(m);
  }
}

BENCHMARK(BM_PickAndPlacePlan)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_JointMove)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_VerticalLine100mm)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  (void)tasks();  // built before any timing
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
