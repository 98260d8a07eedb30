// armlab-hil: impersonates the RX200's servos on a pseudo-terminal. Thin main: options,
// the pty, the bus thread and the control interface.
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <thread>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/endpoint.hpp"
#include "armlab/common/error.hpp"
#include "armlab/dxl/protocol.hpp"
#include "armlab/hil/bus.hpp"
#include "armlab/hil/camera.hpp"
#include "armlab/hil/camera_server.hpp"
#include "armlab/hil/control_server.hpp"
#include "armlab/hil/pty.hpp"
#include "armlab/hil/recorder.hpp"
#include "armlab/hil/serial_link.hpp"
#include "armlab/hil/world.hpp"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop.store(true);
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "armlab-hil: emulates the RX200 arm's Dynamixel servos (Protocol 2.0) on a pseudo-terminal,\n"
      "answering byte for byte as XM430-W350 / XL430-W250 firmware would, with servo dynamics,\n"
      "and serves a control interface (ground truth, back-driving, fault injection) on TCP.\n"
      "It hosts the workspace twin: the board, blocks, gripper contact, and an RGB-D camera\n"
      "that streams rendered frames (--camera) or records them (--record).\n"
      "With --render-checkerboards it only writes views of a checkerboard for intrinsic\n"
      "calibration and exits.\n"
      "Prints 'armlab-hil: pty PATH', 'armlab-hil: control HOST:PORT' and, with --camera,\n"
      "'armlab-hil: camera HOST:PORT' on stdout when ready."};
  std::string config_path = armlab::default_config_path().string();
  std::string link;
  bool pace = false;
  std::uint32_t baud = 0;
  std::string control = "127.0.0.1:0";
  bool factory = false;
  double step_ms = 0.5;
  bool realtime = false;
  app.add_option("--config", config_path, "Arm description (YAML) listing the servos to emulate")
      ->capture_default_str();
  app.add_option("--link", link,
                 "Make a symlink at this path to the pty (e.g. /tmp/ttyDXL), removed on exit; an "
                 "existing file that is not a symlink is never replaced");
  app.add_flag("--pace", pace,
               "Pace replies at the bus baud rate (10 bits per byte), wait for each instruction's "
               "own wire time, and honour Return Delay Time, so timing matches a real bus");
  app.add_option(
         "--baud", baud,
         "Bus baud rate in bit/s (default: the config's bus.baud_rate); the servos start set to "
         "it, and one whose Baud Rate register is changed stops hearing the bus")
      ->check(CLI::IsMember(
          {9600U, 57600U, 115200U, 1000000U, 2000000U, 3000000U, 4000000U, 4500000U}));
  app.add_option("--control", control,
                 "Control interface address HOST:PORT; port 0 picks a free port (printed)")
      ->capture_default_str();
  app.add_flag("--factory", factory,
               "Start the servos with e-manual factory defaults (only ID and baud rate preset) "
               "instead of the arm description's drive mode, operating mode, secondary ID and "
               "return delay");
  app.add_option("--physics-step", step_ms, "Physics integration step in milliseconds")
      ->check(CLI::Range(0.05, 5.0))
      ->capture_default_str();
  app.add_flag(
      "--realtime", realtime,
      "Run the bus thread at SCHED_FIFO priority 70 with memory locked, as the servos' own "
      "firmware would answer regardless of load (benchmarks; a warning when refused)");
  std::string board_path = armlab::hil::default_board_path().string();
  std::string scene_path;
  std::uint64_t random_seed = 0;
  int random_blocks = 8;
  int random_stack = 1;
  std::string camera;
  std::string camera_config = armlab::hil::default_camera_config_path().string();
  std::string record_dir;
  std::uint64_t record_every = 1;
  double fps = 0;
  app.add_option("--board", board_path, "Board description (YAML): size, grid, AprilTags")
      ->capture_default_str();
  auto* scene_opt =
      app.add_option("--scene", scene_path, "Scene file (YAML) with the blocks to start with");
  app.add_option("--random-scene", random_seed,
                 "Start with a seeded random scene (see --blocks, --max-stack)")
      ->excludes(scene_opt);
  app.add_option("--blocks", random_blocks, "Cubes in a random scene")
      ->check(CLI::Range(0, 200))
      ->capture_default_str();
  app.add_option("--max-stack", random_stack, "Highest pre-stack in a random scene (1 = none)")
      ->check(CLI::Range(1, 10))
      ->capture_default_str();
  app.add_option("--camera", camera,
                 "Stream the twin's RGB-D frames on HOST:PORT (armlab.camera.v1; port 0 picks a "
                 "free port, printed)");
  app.add_option("--camera-config", camera_config,
                 "Camera description (YAML): intrinsics, mount, noise, lighting")
      ->capture_default_str();
  app.add_option("--record", record_dir,
                 "Write every rendered frame to this folder: colour PNG, 16-bit depth PNG and "
                 "ground-truth JSON");
  app.add_option("--record-every", record_every, "With --record: keep every n-th frame")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  app.add_option("--fps", fps, "Camera frame rate (default: the camera description's)")
      ->check(CLI::Range(0.1, 120.0));
  std::string checkerboard_dir;
  std::size_t checkerboard_count = 15;
  std::uint64_t checkerboard_seed = 1;
  auto* checkerboards = app.add_option(
      "--render-checkerboards", checkerboard_dir,
      "Write views of a 9x6 checkerboard (25 mm squares) held at varied poses in front of the "
      "camera (--camera-config) to this folder, in --record's layout with the board's pose in "
      "the JSON, and exit");
  app.add_option("--count", checkerboard_count, "With --render-checkerboards: how many views")
      ->check(CLI::Range(1, 1000))
      ->needs(checkerboards)
      ->capture_default_str();
  app.add_option("--seed", checkerboard_seed,
                 "With --render-checkerboards: seed of the poses (the noise follows the camera "
                 "description's seed)")
      ->needs(checkerboards)
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  try {
    if (!checkerboard_dir.empty()) {
      const armlab::hil::CameraConfig cc = armlab::hil::load_camera_config(camera_config);
      const auto poses = armlab::hil::record_checkerboard_views(
          checkerboard_dir, cc, armlab::hil::load_board(board_path), armlab::hil::Checkerboard{},
          checkerboard_count, checkerboard_seed);
      std::cout << "armlab-hil: wrote " << poses.size() << " checkerboard views to "
                << checkerboard_dir << std::endl;
      return 0;
    }
    const armlab::ArmConfig config = armlab::load_arm_config(config_path);
    armlab::hil::BusOptions options;
    options.pace = pace;
    options.baud_rate = baud != 0 ? baud : config.bus.baud_rate;
    options.initial_state =
        factory ? armlab::hil::InitialState::kFactory : armlab::hil::InitialState::kConfigured;
    options.physics_step = step_ms * 1e-3;

    const armlab::Endpoint ep = armlab::parse_endpoint(control, "--control", true);
    const std::string& host = ep.host;

    armlab::hil::ServoBus bus(config, options);
    std::mutex mutex;
    // The workspace twin: the joints' physics reaches it through the bus.
    armlab::hil::World world(config, armlab::hil::load_board(board_path));
    if (!scene_path.empty()) world.load(armlab::hil::load_scene(scene_path));
    if (random_seed != 0) {
      armlab::hil::SceneSpec spec;
      spec.blocks = random_blocks;
      spec.max_stack = random_stack;
      world.load(armlab::hil::generate_scene(world.board(), spec, random_seed));
    }
    bus.attach(&world);
    std::unique_ptr<armlab::hil::CameraServer> camera_server;
    if (!camera.empty() || !record_dir.empty()) {
      armlab::hil::CameraConfig cc = armlab::hil::load_camera_config(camera_config);
      if (fps > 0) cc.fps = fps;
      armlab::hil::CameraServerOptions co;
      co.serve = !camera.empty();
      if (co.serve) {
        const armlab::Endpoint cep = armlab::parse_endpoint(camera, "--camera", true);
        co.host = cep.host;
        co.port = cep.port;
      }
      co.record_dir = record_dir;
      co.record_every = record_every;
      camera_server = std::make_unique<armlab::hil::CameraServer>(
          bus, world, mutex, armlab::hil::CameraRenderer(cc, world.board()), co);
    }
    armlab::hil::TwinAccess twin;
    twin.world = &world;
    if (camera_server) {
      twin.set_lighting = [&camera_server](double b, double k) {
        camera_server->set_lighting(b, k);
      };
    }
    armlab::hil::PseudoTerminal pty(link);
    armlab::hil::ControlServer server(bus, mutex, host, ep.port, twin);

    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    std::signal(SIGPIPE, SIG_IGN);

    std::cout << "armlab-hil: pty " << pty.slave_path() << "\n";
    if (!link.empty()) std::cout << "armlab-hil: link " << link << "\n";
    std::cout << "armlab-hil: control " << host << ":" << server.port() << "\n";
    if (camera_server && !camera.empty()) {
      std::cout << "armlab-hil: camera " << armlab::parse_endpoint(camera, "--camera", true).host
                << ":" << camera_server->port() << "\n";
    }
    if (!record_dir.empty()) std::cout << "armlab-hil: recording to " << record_dir << "\n";
    std::cout << "armlab-hil: " << world.blocks().size() << " blocks on the board\n";
    std::cout << "armlab-hil: " << config.servos.size() << " servos at " << options.baud_rate
              << " bit/s" << (pace ? ", paced" : "") << std::endl;

    if (realtime) {
      if (::mlockall(MCL_CURRENT | MCL_FUTURE) != 0) std::cerr << "armlab-hil: mlockall refused\n";
      sched_param sp{};
      sp.sched_priority = 70;
      if (::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &sp) != 0) {
        std::cerr << "armlab-hil: SCHED_FIFO refused; replies may be late under load\n";
      }
    }
    armlab::hil::SerialLink serial(bus, mutex, pty.master_fd(), std::chrono::steady_clock::now());
    serial.run(g_stop);
    if (camera_server) {
      std::cout << "armlab-hil: camera rendered " << camera_server->frames_rendered()
                << " frames, recorded " << camera_server->frames_recorded() << ", skipped "
                << camera_server->frames_skipped() << "\n";
      camera_server.reset();
    }
    bus.attach(nullptr);
    std::cout << "armlab-hil: stopped" << std::endl;
  } catch (const armlab::Error& e) {
    std::cerr << "armlab-hil: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
