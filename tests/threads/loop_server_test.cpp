// The controller's two threads in one process, under real traffic: ControlLoop over the
// emulated servos (their physics stepped on the loop thread as it talks to them) and
// CommandServer on loopback, one client commanding and one observing. Part of
// armlab_thread_tests, which CI also builds and runs under ThreadSanitizer
// (scripts/test-threads): the handoffs between the socket thread and the loop thread (the
// command and urgent queues, the trajectory slots, results, events, the state triple
// buffer, the watchdog's atomics).
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "armlab/controller/command_server.hpp"
#include "armlab/controller/control_loop.hpp"
#include "armlab/host/clients/controller_client.hpp"
#include "controller.pb.h"
#include "support/core_fixture.hpp"

namespace armlab::controller {
namespace {

namespace pb = armlab::controller::v1;
using namespace std::chrono_literals;

class LoopServerTest : public CoreTest {
 public:
  using CoreTest::step_to;
};

// The emulator's clock follows the real one, stepped whenever the loop thread talks to it.
LoopServerTest* g_fixture = nullptr;
Clock::time_point g_start{};
void step_emulator() {
  const double t = std::chrono::duration<double>(Clock::now() - g_start).count();
  g_fixture->step_to(t);
}

TEST_F(LoopServerTest, CommandsStateAndEventsCrossTheThreadsIntact) {
  core_->configure();
  g_fixture = this;
  g_start =
      Clock::now() - std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t_));
  port_.enter = step_emulator;
  LoopOptions options;
  options.realtime = false;
  ControlLoop loop(*core_, options);
  loop.start();
  {
    CommandServer server(config_, loop, "127.0.0.1", 0);
    host::ControllerClient commander("127.0.0.1", server.port(), "commander", true);
    host::ControllerClient observer("127.0.0.1", server.port(), "observer", false);
    commander.set_stream_rate(200);
    observer.set_stream_rate(200);
    commander.set_torque(true);
    // Trajectories back and forth, each replaced halfway by the next, then one to its end.
    const double start = observer.next_state(1s).joints(0).position();
    double waist = start;
    std::uint64_t last = 0;
    for (int k = 0; k < 6; ++k) {
      waist = start + (k % 2 == 0 ? 0.25 : -0.25);
      host::JointTrajectory t;
      t.joint_names = {"waist"};
      t.points.push_back({1.0, {waist}, {}, {}});
      last = commander.send_trajectory(t);
      std::this_thread::sleep_for(300ms);
      const pb::JointState s = observer.next_state(1s);
      ASSERT_GE(s.joints_size(), 3);
    }
    const auto r = commander.wait_result(last, 3s);
    ASSERT_TRUE(r.has_value()) << "no final status for trajectory " << last;
    EXPECT_TRUE(r->succeeded) << r->state << ": " << r->reason;
    const pb::JointState s = observer.next_state(1s);
    EXPECT_NEAR(s.joints(0).position(), waist, 0.01);
    // An emergency stop overtakes whatever is queued; the loop kept its rate throughout.
    commander.emergency_stop();
    const pb::ControllerStatus st = observer.next_status(1s);
    EXPECT_GT(st.loop().cycles(), 400U);
    EXPECT_FALSE(st.moving());
    server.stop();
  }
  loop.stop();
  port_.enter = nullptr;
  g_fixture = nullptr;
}

}  // namespace
}  // namespace armlab::controller
