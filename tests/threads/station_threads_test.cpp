// The control station's threads in one process, under a page's traffic: the controller's
// loop and command server over the emulated servos (as loop_server_test runs them), the
// twin's camera rendering on its thread, and the station with its own (the camera's frames,
// the detector, the state feed, the jobs, HTTP) while three clients at once fetch frames,
// follow the state events and send commands: torque, a jog, the emergency stop in the middle
// of it. Part of armlab_thread_tests, which CI also runs under ThreadSanitizer
// (scripts/test-threads): the frame and overlay handoffs, the encoded-frame cache, the
// calibration store, the event log and the job thread.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "armlab/common/workspace.hpp"
#include "armlab/controller/command_server.hpp"
#include "armlab/controller/control_loop.hpp"
#include "armlab/hil/bus.hpp"
#include "armlab/hil/camera_server.hpp"
#include "armlab/hil/world.hpp"
#include "armlab/host/station/station.hpp"
#include "support/core_fixture.hpp"
#include "support/small_camera.hpp"

// Last: it brings <resolv.h>, whose _res macro breaks Eigen's headers.
#include <httplib.h>

namespace armlab::controller {
namespace {

using namespace std::chrono_literals;
using json = nlohmann::json;

class StationThreadsTest : public CoreTest {
 public:
  using CoreTest::step_to;
};

StationThreadsTest* g_fixture = nullptr;
Clock::time_point g_start{};
void step_emulator() {
  const double t = std::chrono::duration<double>(Clock::now() - g_start).count();
  g_fixture->step_to(t);
}

using test::small_camera;

TEST_F(StationThreadsTest, FramesStateAndCommandsCrossTheStationsThreads) {
  core_->configure();
  g_fixture = this;
  g_start =
      Clock::now() - std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t_));
  port_.enter = step_emulator;
  LoopOptions loop_options;
  loop_options.realtime = false;
  ControlLoop loop(*core_, loop_options);
  loop.start();
  const std::filesystem::path teach = std::filesystem::temp_directory_path() /
                                      ("armlab-station-threads-" + std::to_string(::getpid()));
  std::filesystem::create_directories(teach);
  {
    CommandServer server(config_, loop, "127.0.0.1", 0);
    // The camera watches a twin of its own (the controller's servos are CoreTest's).
    hil::ServoBus bus(config_, hil::BusOptions{});
    std::mutex twin_mutex;
    hil::World world(config_, workspace::load_board(workspace::default_board_path()));
    hil::CameraServer camera(bus, world, twin_mutex,
                             hil::CameraRenderer(small_camera(), world.board()), {});

    host::station::StationOptions o;
    o.config = config_;
    o.controller = "127.0.0.1:" + std::to_string(server.port());
    o.camera = "127.0.0.1:" + std::to_string(camera.port());
    o.board = workspace::default_board_path();
    o.teach_dir = teach;
    host::station::Station station(o);
    std::thread serving([&] { station.run(); });

    // A viewer fetching frames of two views, a listener on the state events, a commander.
    std::atomic<int> frames{0}, states{0};
    std::thread viewer([&] {
      httplib::Client http("127.0.0.1", station.port());
      http.set_read_timeout(5s);
      std::uint64_t after = 0;
      for (int k = 0; k < 16; ++k) {
        const char* view = k % 2 == 0 ? "colour" : "depth";
        auto r = http.Get("/api/frame/" + std::string(view) +
                          ".jpg?after=" + std::to_string(after) + "&width=160");
        if (r && r->status == 200) {
          ++frames;
          after = std::stoull(r->get_header_value("X-Frame-Index"));
        }
        (void)http.Get("/api/overlay");
        (void)http.Get("/api/pixel?view=colour&u=40&v=30");
      }
    });
    std::thread listener([&] {
      httplib::Client http("127.0.0.1", station.port());
      http.set_read_timeout(5s);
      (void)http.Get("/api/events", [&](const char* data, std::size_t n) {
        const std::string chunk(data, n);
        for (std::size_t at = chunk.find("event: state"); at != std::string::npos;
             at = chunk.find("event: state", at + 1))
          ++states;
        return states < 40;
      });
    });
    httplib::Client http("127.0.0.1", station.port());
    http.set_read_timeout(5s);
    const auto post = [&](const std::string& name, const json& body) {
      auto r = http.Post("/api/command/" + name, body.dump(), "application/json");
      return r ? r->status : -1;
    };
    EXPECT_EQ(post("torque", {{"on", true}}), 200);
    std::vector<double> goal(config_.home.begin(), config_.home.end());
    goal[0] += 0.3;
    EXPECT_EQ(post("jog", {{"joints", goal}, {"seconds", 1.0}}), 200);
    std::this_thread::sleep_for(300ms);
    EXPECT_EQ(post("emergency-stop", json::object()), 200);
    auto info = http.Get("/api/info");
    ASSERT_TRUE(info);
    EXPECT_EQ(info->status, 200);
    viewer.join();
    listener.join();
    EXPECT_GE(frames.load(), 8) << "frames fetched of 16";
    EXPECT_GE(states.load(), 40);
    station.stop();
    serving.join();
    server.stop();
  }
  loop.stop();
  port_.enter = nullptr;
  g_fixture = nullptr;
  std::filesystem::remove_all(teach);
}

}  // namespace
}  // namespace armlab::controller
