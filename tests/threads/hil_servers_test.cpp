// armlab-hil's threads in one process, wired as its main wires them and under real traffic:
// the serial link serving the bus on one end of a socket pair (the test speaks Dynamixel on
// the other), the control interface on its I/O thread (a HilClient loading scenes,
// back-driving a joint, changing the lighting), and the camera rendering on its own thread
// for a subscriber on loopback; every one of them shares the bus's mutex and the twin. Part
// of armlab_thread_tests, which CI also runs under ThreadSanitizer (scripts/test-threads).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "armlab/dxl/packet.hpp"
#include "armlab/dxl/parser.hpp"
#include "armlab/hil/camera_server.hpp"
#include "armlab/hil/control_server.hpp"
#include "armlab/hil/scene_tracker.hpp"
#include "armlab/hil/serial_link.hpp"
#include "armlab/host/clients/hil_client.hpp"
#include "armlab/io/framed_client.hpp"
#include "camera.pb.h"
#include "hil.pb.h"
#include "support/small_camera.hpp"

namespace armlab::hil {
namespace {

using namespace std::chrono_literals;

using test::small_camera;

// One ping over the link end `fd`; true when its status came back within the timeout.
bool ping(int fd, std::uint8_t id) {
  dxl::PacketBuffer out;
  const std::size_t n = dxl::encode_ping(id, out.storage());
  if (::write(fd, out.data(), n) != static_cast<ssize_t>(n)) return false;
  dxl::StreamParser parser;
  bool answered = false;
  const auto deadline = std::chrono::steady_clock::now() + 2s;
  while (!answered && std::chrono::steady_clock::now() < deadline) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) continue;
    std::array<std::uint8_t, 256> buf{};
    const ssize_t got = ::read(fd, buf.data(), buf.size());
    if (got <= 0) return false;
    parser.feed(
        std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(got)),
        [&](const dxl::Packet& packet) { answered = packet.id == id && packet.is_status(); });
  }
  return answered;
}

TEST(HilServers, TheBusControlAndCameraThreadsShareTheTwin) {
  // Given the emulator's parts as armlab-hil runs them
  const ArmConfig config = load_arm_config(default_config_path());
  ServoBus bus(config, BusOptions{});
  std::mutex mutex;
  World world(config, load_board(default_board_path()));
  SceneTracker tracker(world);
  bus.attach(&tracker);
  CameraServer camera(bus, world, mutex, CameraRenderer(small_camera(), world.board()), {});
  TwinAccess twin{&world, &tracker, [&](double b, double k) { camera.set_lighting(b, k); }};
  ControlServer control(bus, mutex, "127.0.0.1", 0, twin);
  int fds[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
  ::fcntl(fds[0], F_SETFL, ::fcntl(fds[0], F_GETFL) | O_NONBLOCK);  // as the pty's master
  SerialLink link(bus, mutex, fds[0], std::chrono::steady_clock::now());
  std::atomic<bool> stop{false};
  std::thread bus_thread([&] { link.run(stop); });

  // When a subscriber watches, the control interface changes the world and the bus is talked to
  io::FramedClient subscriber("camera", "127.0.0.1", camera.port(), 5s, 64U << 20);
  camera::v1::CameraSubscribe subscribe;
  subscribe.set_colour(true);
  subscribe.set_depth(true);
  subscriber.send(subscribe);
  host::HilClient client("127.0.0.1", control.port(), 10s);
  int frames = 0, pings = 0;
  for (int round = 0; round < 6; ++round) {
    if (round == 1) client.load_random_scene({round + 1U, 6, 2, 1});
    if (round == 3) client.back_drive("elbow", 0.4, 2.0);
    if (round == 4) client.set_lighting(1.3, 4500);
    pings += ping(fds[1], static_cast<std::uint8_t>(1 + round % 7)) ? 1 : 0;
    (void)client.state();
    (void)client.world();
    camera::v1::CameraFrame frame;
    if (subscriber.read(frame, 20s) == io::FramedClient::Read::kMessage) ++frames;
  }

  // Then every exchange went through on every thread
  EXPECT_EQ(pings, 6);
  EXPECT_EQ(frames, 6);
  EXPECT_GE(camera.frames_rendered(), 6U);
  EXPECT_EQ(client.world().blocks_size(), 7) << "6 cubes and 1 distractor";
  subscriber.shutdown();
  stop = true;
  bus_thread.join();
  bus.attach(nullptr);
  ::close(fds[0]);
  ::close(fds[1]);
}

}  // namespace
}  // namespace armlab::hil
