// The control cycle allocates nothing: 10,000 cycles under a counting operator new.
// Its own binary, since it replaces the global allocation functions.
#include <atomic>
#include <cstdlib>
#include <new>
#include <thread>

#include "armlab/controller/control_loop.hpp"
#include "support/counting_allocator.hpp"
#include "support/core_fixture.hpp"

// Allocations count on a thread that counts (t_count), or on every thread but the exempt
// ones while g_count_others is set; never inside the emulator, which stands in for the
// servos and may allocate as it likes.
namespace {
thread_local bool t_count = false;
thread_local bool t_exempt = false;
thread_local int t_in_emulator = 0;
std::atomic<bool> g_count_others{false};
void enter_emulator() {
  ++t_in_emulator;
}
void leave_emulator() {
  --t_in_emulator;
}
}  // namespace
bool armlab::test::counting_now() noexcept {
  return t_in_emulator == 0 &&
         (t_count || (!t_exempt && g_count_others.load(std::memory_order_relaxed)));
}
using armlab::test::g_allocations;

namespace armlab::controller {
namespace {

TEST_F(CoreTest, ZeroAllocationsOver10000CyclesWithATrajectory) {
  port_.enter = enter_emulator;
  port_.leave = leave_emulator;
  core_->configure();
  ASSERT_EQ(send(Command::Kind::kTorqueOn).code, CommandResult::Code::kOk);
  auto traj = move(0.0, 0.5, 3.0);
  auto back = move(1.2, -0.5, 3.0, 8);
  run(10);
  // When 10,000 cycles run, with trajectories accepted along the way
  g_allocations = 0;
  t_count = true;
  for (int k = 0; k < 10; ++k) {
    const CommandResult r = send(Command::Kind::kTrajectory, k % 2 == 0 ? traj.get() : back.get());
    ASSERT_EQ(r.code, CommandResult::Code::kOk);
    run(1000);
    TrajectoryEvent e;
    while (core_->pop_event(e)) {
    }
  }
  t_count = false;
  // Then none of them allocated
  EXPECT_EQ(g_allocations.load(), 0U) << "heap allocations inside the control cycle";
  EXPECT_GT(hil_.counters().instructions, 20000U) << "the bus was really used";
}

// The loop thread itself (ControlLoop::run): commands in, results, events and state out
// through the handoffs, a procedure over cycles and trajectories started from their slots.
TEST_F(CoreTest, TheLoopThreadAllocatesNothingWhileCommandsAndStateFlow) {
  port_.enter = enter_emulator;
  port_.leave = leave_emulator;
  core_->configure();
  LoopOptions options;
  options.realtime = false;
  ControlLoop loop(*core_, options);
  loop.start();  // the thread's creation allocates, before counting starts
  auto traj = move(0.0, 0.5, 3.0);
  auto back = move(1.2, -0.5, 3.0, 8);
  // This thread plays the command server: exempt; every other one counts.
  t_exempt = true;
  g_allocations = 0;
  g_count_others = true;
  std::uint64_t sequence = 0;
  int results = 0;
  int events = 0;
  const auto command = [&](Command::Kind kind, const Trajectory* t) {
    Command c;
    c.kind = kind;
    c.sequence = ++sequence;
    if (t != nullptr) *loop.prepare_trajectory() = *t;
    loop.client_seen(Clock::now(), true);
    ASSERT_TRUE(loop.send(c, t != nullptr));
    CommandResult r;
    for (int i = 0; i < 2000; ++i) {
      TrajectoryEvent e;
      while (loop.pop_event(e)) ++events;
      (void)loop.latest();
      if (loop.pop_result(r) && r.sequence == c.sequence) {
        ++results;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    ADD_FAILURE() << "no result for command " << c.sequence;
  };
  command(Command::Kind::kTorqueOn, nullptr);
  for (int k = 0; k < 6; ++k) {
    command(Command::Kind::kTrajectory, k % 2 == 0 ? traj.get() : back.get());
    for (int i = 0; i < 40; ++i) {
      loop.client_seen(Clock::now(), true);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  command(Command::Kind::kStop, nullptr);
  command(Command::Kind::kHold, nullptr);
  command(Command::Kind::kTorqueOff, nullptr);
  const std::uint64_t cycles = loop.latest().cycles;
  g_count_others = false;
  t_exempt = false;
  loop.stop();
  EXPECT_EQ(g_allocations.load(), 0U) << "heap allocations on the loop thread";
  EXPECT_EQ(results, 10);
  EXPECT_GT(events, 6) << "trajectory events came through";
  EXPECT_GT(cycles, 200U) << "the loop ran";
  EXPECT_GT(core_->extra_done(), 5U) << "health reads and the torque steps ran as extras";
}

}  // namespace
}  // namespace armlab::controller
