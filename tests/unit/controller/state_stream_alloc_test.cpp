// Streaming state allocates nothing per message: the command server's state encoding
// (StateStream) and a framed session's write path, driven 2,000 times after a warm-up on the
// server's I/O thread under a counting operator new, while a client reads on loopback.
// Its own binary, since it replaces the global allocation functions.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <future>
#include <memory>
#include <new>
#include <thread>

#include "armlab/common/arm_config.hpp"
#include "armlab/controller/state_stream.hpp"
#include "armlab/io/framed_client.hpp"
#include "armlab/io/framed_server.hpp"
#include "controller.pb.h"
#include "support/counting_allocator.hpp"

// Allocations count while `g_counting` is set on the thread making them.
namespace {
thread_local bool g_counting = false;
}  // namespace
bool armlab::test::counting_now() noexcept {
  return g_counting;
}
using armlab::test::g_allocations;

namespace armlab::controller {
namespace {

using namespace std::chrono_literals;
namespace pb = armlab::controller::v1;

const ArmConfig& config() {
  static const ArmConfig c = load_arm_config(ARMLAB_SOURCE_DIR "/config/rx200.yaml");
  return c;
}

// A healthy, moving arm as the loop publishes it.
LoopState moving_arm(int step) {
  LoopState st;
  st.state.lifecycle = Lifecycle::kActive;
  st.state.motion = Motion::kTrajectory;
  st.state.stamp_ns = 1'000'000'000 + step * 10'000'000LL;
  st.state.joints = config().joints.size();
  for (std::size_t j = 0; j < st.state.joints; ++j) {
    st.state.position[j] = 0.01 * static_cast<double>(step) + static_cast<double>(j);
    st.state.commanded[j] = st.state.position[j] + 0.001;
  }
  st.state.servos = config().servos.size();
  for (std::size_t k = 0; k < st.state.servos; ++k) {
    st.state.servo_id[k] = config().servos[k].id;
    st.state.responding[k] = true;
    st.state.temperature[k] = 35;
    st.state.voltage[k] = 120;
  }
  st.rate = 200;
  st.cycles = static_cast<std::uint64_t>(step) * 2;
  return st;
}

// The server side of the stream: on each drained write queue, the next state goes out as
// JointState + ControllerStatus, as the command server sends them.
struct Streamer {
  int warmup = 200;
  int messages = 2000;  // counted pairs
  int step = 0;
  StateStream stream{config()};
  const std::string commander = "a client named at length";  // beyond the short-string buffer
  std::promise<void> done;
  std::atomic<std::uint64_t> counted_messages{0};

  void next(io::FramedSession& s) {
    if (step == warmup) g_counting = true;
    if (step == warmup + messages) {
      g_counting = false;
      done.set_value();
      return;
    }
    const LoopState st = moving_arm(step++);
    s.send(stream.joint_state(st));
    s.send(stream.controller_status(st, commander));
    if (g_counting) counted_messages += 2;
  }
};

TEST(StateStreamAllocations, StreamingStateAllocatesNothingPerMessage) {
  Streamer streamer;
  io::SessionHandlers h;
  h.on_open = [&](const std::shared_ptr<io::FramedSession>& s) { streamer.next(*s); };
  h.on_frame = [](io::FramedSession&, std::string_view) {};
  h.on_drained = [&](io::FramedSession& s) {
    if (streamer.step <= streamer.warmup + streamer.messages) streamer.next(s);
  };
  io::FramedServer server("127.0.0.1", 0, io::SessionLimits{}, h, "stream on");
  server.start();
  // Given a client that reads everything the server streams
  io::FramedClient client("stream", "127.0.0.1", server.port(), 2000ms);
  std::atomic<int> received{0};
  std::thread reader([&] {
    pb::ServerMessage m;
    try {
      while (client.read(m, 5000ms) == io::FramedClient::Read::kMessage) ++received;
    } catch (const std::exception&) {
    }
  });
  // When 2,000 states go out after the warm-up
  auto finished = streamer.done.get_future();
  ASSERT_EQ(finished.wait_for(30s), std::future_status::ready) << "the stream did not finish";
  const int sent = 2 * (streamer.warmup + streamer.messages);
  const auto end = std::chrono::steady_clock::now() + 10s;
  while (received.load() < sent && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(1ms);
  client.shutdown();
  reader.join();
  server.stop();
  // Then the server's thread allocated nothing for them
  const double per_message = static_cast<double>(g_allocations.load()) /
                             static_cast<double>(streamer.counted_messages.load());
  std::printf("state stream: %llu allocations for %llu messages (%.3f per message)\n",
              static_cast<unsigned long long>(g_allocations.load()),
              static_cast<unsigned long long>(streamer.counted_messages.load()), per_message);
  EXPECT_EQ(g_allocations.load(), 0U) << per_message << " allocations per message";
  EXPECT_EQ(streamer.counted_messages.load(), 4000U);
  EXPECT_EQ(received.load(), sent) << "the client read the whole stream";
}

}  // namespace
}  // namespace armlab::controller
