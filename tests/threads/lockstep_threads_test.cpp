// Lockstep in one process, every thread of it: the controller's loop on SimulatedClock, its
// command server, a lockstep client (the host's clock on the same file, with its reader and
// heartbeat threads) and the emulator's advancer on a thread of its own. Part of
// armlab_thread_tests, which CI also runs under ThreadSanitizer (scripts/test-threads): the
// clock's slots, kicks and counts between the threads.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <thread>

#include "armlab/controller/command_server.hpp"
#include "armlab/controller/control_loop.hpp"
#include "armlab/host/clients/controller_client.hpp"
#include "armlab/host/clients/host_clock.hpp"
#include "armlab/io/sim_clock.hpp"
#include "controller.pb.h"
#include "support/core_fixture.hpp"

namespace armlab::controller {
namespace {

namespace pb = armlab::controller::v1;
using namespace std::chrono_literals;

class LockstepThreadsTest : public CoreTest {
 public:
  using CoreTest::step_to;
};

// The emulated servos' physics follows the simulated clock, stepped whenever the loop
// talks to them.
LockstepThreadsTest* g_fixture = nullptr;
io::SimClock* g_clock = nullptr;
void step_emulator() {
  g_fixture->step_to(g_clock->now());
}

TEST_F(LockstepThreadsTest, ATrajectoryTakesItsDurationInSimulatedTime) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("armlab-lockstep-threads-" + std::to_string(::getpid()));
  auto owner = io::SimClock::create(path);
  auto shared = io::SimClock::attach(path);  // the controller's mapping, as in its process
  core_->configure();
  g_fixture = this;
  g_clock = shared.get();
  port_.enter = step_emulator;
  std::atomic<bool> stop{false};
  std::thread advancer([&] {
    while (!stop) {
      const std::uint32_t seen = owner->activity();
      if (!owner->advance(0, [](std::int64_t) {}).moved)
        owner->wait_activity(seen, std::chrono::milliseconds(1));
    }
  });
  SimulatedClock simulated(*shared);
  LoopOptions options;
  options.realtime = false;
  ControlLoop loop(*core_, options, &simulated);
  loop.start();
  host::clock::use_lockstep(path);
  {
    CommandServer server(config_, loop, "127.0.0.1", 0);
    host::ControllerClient commander("127.0.0.1", server.port(), "commander", true);
    commander.set_torque(true);
    const double start = commander.next_state(1s).joints(0).position();
    host::JointTrajectory t;
    t.joint_names = {"waist"};
    t.points.push_back({1.0, {start + 0.3}, {}, {}});
    const double t0 = host::clock::now();
    const auto r = commander.execute(t, 5s);
    const double took = host::clock::now() - t0;
    EXPECT_TRUE(r.succeeded) << r.state << ": " << r.reason;
    // Its 1 s, plus a cycle or two on either side (the command's, the result's): simulated
    // time, however long the threads took on this machine.
    EXPECT_GT(took, 1.0 - 1e-6) << took;  // (sent from a stream's wake, a nanosecond late)
    EXPECT_LT(took, 1.05) << took;
    const double before = host::clock::now();
    host::clock::sleep_for(2s);
    EXPECT_NEAR(host::clock::now() - before, 2.0, 1e-6) << "the clock stops at the deadline";
    const pb::JointState s = commander.next_state(1s);
    EXPECT_NEAR(s.joints(0).position(), start + 0.3, 0.01);
    const pb::ControllerStatus st = commander.next_status(1s);
    EXPECT_EQ(st.loop().overruns(), 0U);
    EXPECT_GT(st.loop().cycles(), 500U) << "3 s of simulated time at 200 Hz";
    server.stop();
  }
  host::clock::use_monotonic();
  loop.stop();
  stop = true;
  advancer.join();
  port_.enter = nullptr;
  g_fixture = nullptr;
  g_clock = nullptr;
}

}  // namespace
}  // namespace armlab::controller
