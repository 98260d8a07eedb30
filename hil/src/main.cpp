// armlab-hil: impersonates the RX200's servos on a pseudo-terminal. Thin main: options,
// the pty, the bus thread and the control interface.
//
// Standard output carries what other programs read: the ready lines ("armlab-hil: pty PATH",
// "armlab-hil: control HOST:PORT", "armlab-hil: camera HOST:PORT"), a command's result and
// "armlab-hil: stopped". Diagnostics and progress go to the log (spdlog, standard error).
#include <pthread.h>
#include <sched.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/mman.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/contests.hpp"
#include "armlab/common/endpoint.hpp"
#include "armlab/common/error.hpp"
#include "armlab/common/sanitizers.hpp"
#include "armlab/hil/bus.hpp"
#include "armlab/hil/camera.hpp"
#include "armlab/hil/camera_server.hpp"
#include "armlab/hil/contest_scenes.hpp"
#include "armlab/hil/control_server.hpp"
#include "armlab/hil/pty.hpp"
#include "armlab/hil/recorder.hpp"
#include "armlab/hil/scene.hpp"
#include "armlab/hil/scene_tracker.hpp"
#include "armlab/hil/serial_link.hpp"
#include "armlab/hil/world.hpp"
#include "armlab/io/sim_clock.hpp"

namespace {

namespace hil = armlab::hil;

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop.store(true);
}

constexpr const char* kDescription =
    "armlab-hil: emulates the RX200 arm's Dynamixel servos (Protocol 2.0) on a pseudo-terminal,\n"
    "answering byte for byte as XM430-W350 / XL430-W250 firmware would, with servo dynamics,\n"
    "and serves a control interface (ground truth, back-driving, fault injection) on TCP.\n"
    "It hosts the workspace twin: the board, blocks, gripper contact, and an RGB-D camera\n"
    "that streams rendered frames (--camera) or records them (--record).\n"
    "With --render-checkerboards it only writes views of a checkerboard for intrinsic\n"
    "calibration and exits.\n"
    "Prints 'armlab-hil: pty PATH', 'armlab-hil: control HOST:PORT' and, with --camera,\n"
    "'armlab-hil: camera HOST:PORT' on stdout when ready; diagnostics go to stderr.";

struct Options {
  // The bus
  std::string config_path = armlab::default_config_path().string();
  std::string link;
  bool pace = false;
  std::uint32_t baud = 0;  // [bit/s] 0: the config's
  std::string control = "127.0.0.1:0";
  bool factory = false;
  double step_ms = 0.5;  // [ms]
  bool realtime = false;
  std::string lockstep;  // the simulated clock's file; empty: real time
  std::string log_level = "info";
  // The workspace twin
  std::string board_path = hil::default_board_path().string();
  std::string scene_path;
  std::uint64_t random_seed = 0;  // 0: no random scene
  int random_blocks = 8;
  int random_stack = 1;
  std::string contest;  // --contest NAME: its starting board at --level from --seed
  int contest_level = 1;
  std::uint64_t seed = 1;  // --contest's scene, or --render-checkerboards' poses
  bool blocks_given = false;
  bool seed_given = false;
  std::string camera;
  std::string camera_config = hil::default_camera_config_path().string();
  std::string record_dir;
  std::uint64_t record_every = 1;
  double fps = 0;  // [Hz] 0: the camera description's
  // --render-checkerboards
  std::string checkerboard_dir;
  std::size_t checkerboard_count = 15;
};

void add_bus_options(CLI::App& app, Options& o) {
  app.add_option("--config", o.config_path, "Arm description (YAML) listing the servos to emulate")
      ->capture_default_str();
  app.add_option("--link", o.link,
                 "Make a symlink at this path to the pty (e.g. /tmp/ttyDXL), removed on exit; an "
                 "existing file that is not a symlink is never replaced");
  app.add_flag("--pace", o.pace,
               "Pace replies at the bus baud rate (10 bits per byte), wait for each instruction's "
               "own wire time, and honour Return Delay Time, so timing matches a real bus");
  app.add_option(
         "--baud", o.baud,
         "Bus baud rate in bit/s (default: the config's bus.baud_rate); the servos start set to "
         "it, and one whose Baud Rate register is changed stops hearing the bus")
      ->check(CLI::IsMember(
          {9600U, 57600U, 115200U, 1000000U, 2000000U, 3000000U, 4000000U, 4500000U}));
  app.add_option("--control", o.control,
                 "Control interface address HOST:PORT; port 0 picks a free port (printed). At "
                 "most 16 sessions (a newcomer closes the oldest one that has not yet sent a whole "
                 "request), each request at most 256 KiB, 1 MiB of replies unread")
      ->capture_default_str();
  app.add_flag("--factory", o.factory,
               "Start the servos with e-manual factory defaults (only ID and baud rate preset) "
               "instead of the arm description's drive mode, operating mode, secondary ID and "
               "return delay");
  app.add_option("--physics-step", o.step_ms, "Physics integration step in milliseconds")
      ->check(CLI::Range(0.05, 5.0))
      ->capture_default_str();
  app.add_flag(
      "--realtime", o.realtime,
      "Run the bus thread at SCHED_FIFO priority 70 with memory locked, as the servos' own "
      "firmware would answer regardless of load (benchmarks; a warning when refused)");
  app.add_option("--lockstep", o.lockstep,
                 "Own a simulated clock in a file made at this path: the bus answers at once, "
                 "the clock moves one step (to the earliest time a program waits for) whenever "
                 "armlab-controller --lockstep, armlab-host --lockstep and the messages between "
                 "them are all waiting, and the camera renders only when asked. Runs as fast as "
                 "the CPU allows, the same for the same seed (evaluation; see docs/evaluation.md)");
  app.add_option("--log-level", o.log_level, "Diagnostics on stderr from this level up")
      ->check(CLI::IsMember(
          std::vector<std::string>{"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
}

// --contest NAME --level L [--seed S]: a contest's starting board instead of a scene file or
// a random scene. --seed also seeds --render-checkerboards' poses.
CLI::Option* add_contest_options(CLI::App& app, Options& o, std::vector<CLI::Option*> scenes) {
  auto* contest = app.add_option("--contest", o.contest,
                                 "Start with a contest's seeded starting board (" +
                                     armlab::contest::contest_names() + "; see --level, --seed)");
  for (CLI::Option* s : scenes) contest->excludes(s);
  app.add_option("--level", o.contest_level, "With --contest: the level (1..3; to-the-sky: 1)")
      ->needs(contest)
      ->capture_default_str();
  app.add_option("--seed", o.seed,
                 "Seed of --contest's board, or of --render-checkerboards' poses (their noise "
                 "follows the camera description's seed)")
      ->each([&o](const std::string&) { o.seed_given = true; })
      ->capture_default_str();
  return contest;
}

void add_twin_options(CLI::App& app, Options& o) {
  app.add_option("--board", o.board_path, "Board description (YAML): size, grid, AprilTags")
      ->capture_default_str();
  auto* scene_opt =
      app.add_option("--scene", o.scene_path, "Scene file (YAML) with the blocks to start with");
  auto* random_opt = app.add_option("--random-scene", o.random_seed,
                                    "Start with a seeded random scene (see --blocks, --max-stack)")
                         ->excludes(scene_opt);
  auto* contest_opt = add_contest_options(app, o, {scene_opt, random_opt});
  app.add_option("--blocks", o.random_blocks,
                 "Cubes in a random scene; with --contest to-the-sky, its small cubes (1.." +
                     std::to_string(hil::kMaxSkyBlocks) + ", default " +
                     std::to_string(hil::kSkyDefaultBlocks) + ")")
      ->check(CLI::Range(0, hil::kMaxSceneObjects))
      ->each([&o](const std::string&) { o.blocks_given = true; })
      ->capture_default_str();
  app.add_option("--max-stack", o.random_stack, "Highest pre-stack in a random scene (1 = none)")
      ->check(CLI::Range(1, 10))
      ->excludes(contest_opt)
      ->capture_default_str();
  app.add_option("--camera", o.camera,
                 "Stream the twin's RGB-D frames on HOST:PORT (armlab.camera.v1; port 0 picks a "
                 "free port, printed). At most 16 sessions, each request at most 4 KiB, 16 MiB of "
                 "frames unsent");
  app.add_option("--camera-config", o.camera_config,
                 "Camera description (YAML): intrinsics, mount, noise, lighting")
      ->capture_default_str();
  app.add_option("--record", o.record_dir,
                 "Write every rendered frame to this folder: colour PNG, 16-bit depth PNG and "
                 "ground-truth JSON");
  app.add_option("--record-every", o.record_every, "With --record: keep every n-th frame")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  app.add_option("--fps", o.fps, "Camera frame rate (default: the camera description's)")
      ->check(CLI::Range(0.1, 120.0));
}

void add_checkerboard_options(CLI::App& app, Options& o) {
  auto* checkerboards = app.add_option(
      "--render-checkerboards", o.checkerboard_dir,
      "Write views of a 9x6 checkerboard (25 mm squares) held at varied poses in front of the "
      "camera (--camera-config) to this folder, in --record's layout with the board's pose in "
      "the JSON, and exit");
  app.add_option("--count", o.checkerboard_count, "With --render-checkerboards: how many views")
      ->check(CLI::Range(1, 1000))
      ->needs(checkerboards)
      ->capture_default_str();
}

// The default logger writes to stderr, so that stdout keeps only the lines programs read.
void setup_logging(const std::string& level) {
  auto logger = spdlog::stderr_color_mt("armlab-hil");
  logger->set_pattern("[%H:%M:%S.%e] armlab-hil %^%l%$: %v");
  logger->set_level(spdlog::level::from_str(level));
  spdlog::set_default_logger(std::move(logger));
}

int render_checkerboards(const Options& o) {
  const hil::CameraConfig cc = hil::load_camera_config(o.camera_config);
  const auto poses =
      hil::record_checkerboard_views(o.checkerboard_dir, cc, hil::load_board(o.board_path),
                                     hil::Checkerboard{}, o.checkerboard_count, o.seed);
  std::cout << "armlab-hil: wrote " << poses.size() << " checkerboard views to "
            << o.checkerboard_dir << std::endl;
  return 0;
}

hil::BusOptions bus_options(const Options& o, const armlab::ArmConfig& config) {
  hil::BusOptions options;
  options.pace = o.pace;
  options.baud_rate = o.baud != 0 ? o.baud : config.bus.baud_rate;
  options.initial_state = o.factory ? hil::InitialState::kFactory : hil::InitialState::kConfigured;
  options.physics_step = o.step_ms * 1e-3;
  return options;
}

// The blocks the twin starts with: a scene file, a seeded random scene, a contest's board,
// or none.
void load_first_scene(hil::SceneTracker& tracker, const Options& o) {
  hil::World& world = tracker.world();
  if (!o.scene_path.empty()) world.load(hil::load_scene(o.scene_path));
  if (o.random_seed != 0) {
    hil::SceneSpec spec;
    spec.blocks = o.random_blocks;
    spec.max_stack = o.random_stack;
    world.load(hil::generate_scene(world.board(), spec, o.random_seed));
  }
  std::optional<hil::ContestOrigin> origin;
  if (!o.contest.empty()) {
    origin = hil::ContestOrigin{armlab::contest::parse_contest(o.contest), o.contest_level, o.seed,
                                o.blocks_given ? o.random_blocks : 0};
    armlab::contest::check_level(origin->contest, origin->level);
    world.load(hil::contest_scene(world.board(), origin->contest, origin->level, origin->seed,
                                  origin->blocks));
    origin->blocks = static_cast<int>(world.blocks().size());
    spdlog::info("contest {} level {} from seed {}", o.contest, o.contest_level, o.seed);
  }
  tracker.loaded(0, origin);
  spdlog::info("{} blocks on the board", world.blocks().size());
}

// --seed seeds a contest's board or the checkerboards' poses, nothing else.
void check_seed_use(const Options& o) {
  if (o.seed_given && o.contest.empty() && o.checkerboard_dir.empty())
    throw armlab::Error("--seed " + std::to_string(o.seed) +
                        ": it seeds --contest's board or --render-checkerboards' poses; give one");
}

// The camera's stream (--camera) and recorder (--record), or none.
std::unique_ptr<hil::CameraServer> make_camera_server(const Options& o, hil::ServoBus& bus,
                                                      hil::World& world, std::mutex& mutex) {
  if (o.camera.empty() && o.record_dir.empty()) return nullptr;
  hil::CameraConfig cc = hil::load_camera_config(o.camera_config);
  if (o.fps > 0) cc.fps = o.fps;
  hil::CameraServerOptions co;
  co.serve = !o.camera.empty();
  if (co.serve) {
    const armlab::Endpoint cep = armlab::parse_endpoint(o.camera, "--camera", true);
    co.host = cep.host;
    co.port = cep.port;
  }
  co.record_dir = o.record_dir;
  co.record_every = o.record_every;
  co.on_request = !o.lockstep.empty();
  if (!o.record_dir.empty()) spdlog::info("recording to {}", o.record_dir);
  return std::make_unique<hil::CameraServer>(bus, world, mutex,
                                             hil::CameraRenderer(cc, world.board()), co);
}

// SCHED_FIFO and locked memory for the bus thread (this one); a warning when refused.
void enter_realtime() {
#if ARMLAB_SANITIZED
  spdlog::info("memory locking skipped: a sanitizer maps too much to lock");
#else
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) != 0) spdlog::warn("mlockall refused");
#endif
  sched_param sp{};
  sp.sched_priority = 70;
  if (::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &sp) != 0)
    spdlog::warn("SCHED_FIFO refused; replies may be late under load");
}

int run(const Options& o) {
  const armlab::ArmConfig config = armlab::load_arm_config(o.config_path);
  const hil::BusOptions options = bus_options(o, config);
  const armlab::Endpoint ep = armlab::parse_endpoint(o.control, "--control", true);

  // The clock first: the camera and the link run on it.
  std::unique_ptr<armlab::io::SimClock> clock;
  if (!o.lockstep.empty()) {
    if (o.realtime)
      throw armlab::Error("--lockstep and --realtime: simulated time has no deadlines");
    clock = armlab::io::SimClock::create(o.lockstep);
    spdlog::info("lockstep: simulated clock at {}", o.lockstep);
  }
  hil::ServoBus bus(config, options);
  std::mutex mutex;
  // The workspace twin: the joints' physics reaches it through the bus.
  hil::World world(config, hil::load_board(o.board_path));
  hil::SceneTracker tracker(world);  // the bus steps the world through it
  load_first_scene(tracker, o);
  bus.attach(&tracker);
  std::unique_ptr<hil::CameraServer> camera_server = make_camera_server(o, bus, world, mutex);
  hil::TwinAccess twin;
  twin.world = &world;
  twin.tracker = &tracker;
  if (camera_server) {
    twin.set_lighting = [&camera_server](double b, double k) { camera_server->set_lighting(b, k); };
  }
  hil::PseudoTerminal pty(o.link);
  hil::ControlServer server(bus, mutex, ep.host, ep.port, twin);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGPIPE, SIG_IGN);

  // Real time (and memory locking, which can take a while) before saying it is ready, so
  // that the serial link answers as soon as a client sees the ready lines.
  if (o.realtime) enter_realtime();
  std::cout << "armlab-hil: pty " << pty.slave_path() << "\n";
  if (!o.link.empty()) spdlog::info("link {}", o.link);
  std::cout << "armlab-hil: control " << ep.host << ":" << server.port() << "\n";
  if (camera_server && !o.camera.empty()) {
    std::cout << "armlab-hil: camera " << armlab::parse_endpoint(o.camera, "--camera", true).host
              << ":" << camera_server->port() << "\n";
  }
  std::cout << std::flush;
  spdlog::info("{} servos at {} bit/s{}", config.servos.size(), options.baud_rate,
               o.pace ? ", paced" : "");

  hil::SerialLink serial(bus, mutex, pty.master_fd(), std::chrono::steady_clock::now());
  if (clock) {
    serial.run_lockstep(g_stop, *clock);
    spdlog::info("lockstep: stopped at {:.3f} s simulated", clock->now());
  } else {
    serial.run(g_stop);
  }
  if (camera_server) {
    spdlog::info("camera rendered {} frames, recorded {}, skipped {}",
                 camera_server->frames_rendered(), camera_server->frames_recorded(),
                 camera_server->frames_skipped());
    camera_server.reset();
  }
  bus.attach(nullptr);
  std::cout << "armlab-hil: stopped" << std::endl;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{kDescription};
  Options options;
  add_bus_options(app, options);
  add_twin_options(app, options);
  add_checkerboard_options(app, options);
  CLI11_PARSE(app, argc, argv);
  setup_logging(options.log_level);
  try {
    check_seed_use(options);
    if (!options.checkerboard_dir.empty()) return render_checkerboards(options);
    return run(options);
  } catch (const armlab::Error& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
