// control_cycle_bench: the cost of one ControlCore::cycle() against the emulated servos
// in-process (tests/support/emulated_port.hpp), on a simulated clock.
//
// The time a cycle spends inside the emulator (the servos' firmware answering the bytes)
// is taken out: the port's enter/leave hooks add it up and each iteration reports its
// manual time without it, so the figure is the controller's own work per cycle: decoding
// the replies, the checks, sampling, limits and encoding the goals. The emulator's
// physics (ServoBus::advance) runs between cycles, outside the timing. Counters p50_ns and
// p10_ns are the median and tenth percentile of the single cycles: on a shared machine the
// reported mean carries every preemption, they the cycle's own cost.
//
//   BM_CycleHold        torque on, holding still (goals unchanged, health reads now and then)
//   BM_CycleTrajectory  the waist and elbow swinging on cubic trajectories, renewed as they end
//   BM_CycleTorqueOff   teach mode: reads only, the setpoint following the arm
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/controller/bus_master.hpp"
#include "armlab/controller/control_core.hpp"
#include "armlab/hil/bus.hpp"
#include "support/emulated_port.hpp"

namespace {

using armlab::controller::Command;
using armlab::controller::CommandResult;
using armlab::controller::ControlCore;
using Clock = ControlCore::Clock;

// Steady-clock time spent inside the emulator since the last reset.
Clock::time_point g_entered{};
Clock::duration g_in_emulator{};
void enter_emulator() {
  g_entered = Clock::now();
}
void leave_emulator() {
  g_in_emulator += Clock::now() - g_entered;
}

// A core against the emulated arm, configured; time runs from t = 0 s.
struct Rig {
  armlab::ArmConfig config = armlab::load_arm_config(ARMLAB_SOURCE_DIR "/config/rx200.yaml");
  armlab::hil::ServoBus hil{config, armlab::hil::BusOptions{}};
  armlab::test::EmulatedPort port{hil};
  armlab::controller::BusMaster bus{port, config};
  ControlCore core{config, bus};
  std::array<armlab::controller::TrajectoryExecutor, 2> executors{};
  std::size_t next_executor = 0;
  Clock::time_point base = Clock::now() + std::chrono::seconds(1);
  double t = 0;          // [s] simulated
  CommandResult last{};  // of the last command

  Rig() {
    core.configure();
    port.enter = enter_emulator;
    port.leave = leave_emulator;
  }
  [[nodiscard]] Clock::time_point at(double s) const {
    return base + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
  }
  // The next cycle's time, the emulator's physics brought there first (untimed).
  Clock::time_point advance() {
    t += core.period();
    port.set_time(t);
    hil.advance(t);
    core.client_seen(at(t), true);
    return at(t);
  }
  // A command, its procedure run over cycles until its result comes.
  bool command(Command::Kind kind, const armlab::controller::Trajectory* traj = nullptr) {
    Command c;
    c.kind = kind;
    armlab::controller::TrajectoryExecutor* ex = nullptr;
    if (traj != nullptr) {
      ex = &executors[next_executor];
      next_executor = 1 - next_executor;
      ex->load(*traj);
    }
    CommandResult& r = last;
    if (!core.command(c, ex, at(t), r)) {
      for (int i = 0; i < 2000 && !core.pop_result(r); ++i) core.cycle(advance());
    }
    return r.code == CommandResult::Code::kOk;
  }
};

// A cubic move of the waist and the elbow to (waist, elbow) [rad] over `time` [s].
armlab::controller::Trajectory swing(const Rig& rig, double waist, double elbow, double time) {
  armlab::controller::Trajectory t{};
  t.id = 7;
  t.joints = rig.config.arm_joint_count();
  t.active[0] = true;
  t.active[2] = true;
  t.interpolation = armlab::controller::Interpolation::kCubic;
  t.size = 1;
  t.points[0].time = time;
  t.points[0].position[0] = waist;
  t.points[0].position[2] = elbow;
  return t;
}

// Per-cycle times [ns], for their median and tenth percentile: on a shared machine the mean
// carries every preemption, the median and p10 the cycle's own cost.
class Samples {
 public:
  Samples() { ns_.reserve(1U << 22); }
  void add(double ns) {
    if (ns_.size() < ns_.capacity()) ns_.push_back(ns);
  }
  void report(benchmark::State& state) {
    if (ns_.empty()) return;
    std::sort(ns_.begin(), ns_.end());
    state.counters["p10_ns"] = ns_[ns_.size() / 10];
    state.counters["p50_ns"] = ns_[ns_.size() / 2];
  }

 private:
  std::vector<double> ns_;
};

// Times one cycle per iteration, the emulator's share taken out.
void time_cycle(benchmark::State& state, Rig& rig, Samples& samples) {
  const Clock::time_point now = rig.advance();
  g_in_emulator = Clock::duration{};
  const Clock::time_point start = Clock::now();
  rig.core.cycle(now);
  const Clock::duration spent = Clock::now() - start - g_in_emulator;
  const double seconds = std::chrono::duration<double>(spent).count();
  state.SetIterationTime(seconds);
  samples.add(seconds * 1e9);
  armlab::controller::TrajectoryEvent e;
  while (rig.core.pop_event(e)) {
  }
}

void BM_CycleHold(benchmark::State& state) {
  auto rig = std::make_unique<Rig>();  // large (two executors): not on the stack
  if (!rig->command(Command::Kind::kTorqueOn)) state.SkipWithError("torque on failed");
  Samples samples;
  for (auto _ : state) time_cycle(state, *rig, samples);
  samples.report(state);
  state.counters["extra"] = static_cast<double>(rig->core.extra_done());
}

void BM_CycleTrajectory(benchmark::State& state) {
  auto rig = std::make_unique<Rig>();
  if (!rig->command(Command::Kind::kTorqueOn)) state.SkipWithError("torque on failed");
  const auto out = std::make_unique<armlab::controller::Trajectory>(swing(*rig, 0.5, 0.0, 3.0));
  const auto back = std::make_unique<armlab::controller::Trajectory>(swing(*rig, -0.5, 1.2, 3.0));
  int moves = 0;
  Samples samples;
  for (auto _ : state) {
    if (rig->core.state().motion == armlab::controller::Motion::kHold) {
      if (!rig->command(Command::Kind::kTrajectory, moves++ % 2 == 0 ? out.get() : back.get()))
        state.SkipWithError(("trajectory refused: why " +
                             std::to_string(static_cast<int>(rig->last.why)) + ", rule " +
                             std::to_string(static_cast<int>(rig->last.rejection.rule)))
                                .c_str());
    }
    time_cycle(state, *rig, samples);
  }
  samples.report(state);
  state.counters["moves"] = moves;
}

void BM_CycleTorqueOff(benchmark::State& state) {
  auto rig = std::make_unique<Rig>();
  Samples samples;
  for (auto _ : state) time_cycle(state, *rig, samples);
  samples.report(state);
}

BENCHMARK(BM_CycleHold)->UseManualTime()->Unit(benchmark::kNanosecond);
BENCHMARK(BM_CycleTrajectory)->UseManualTime()->Unit(benchmark::kNanosecond);
BENCHMARK(BM_CycleTorqueOff)->UseManualTime()->Unit(benchmark::kNanosecond);

}  // namespace

BENCHMARK_MAIN();
