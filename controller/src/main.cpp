// armlab-controller: the arm's companion-computer program. Thin main: options, the serial
// port, the fixed-rate loop and the command server.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <csignal>
#include <iostream>
#include <memory>
#include <thread>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/auth.hpp"
#include "armlab/common/endpoint.hpp"
#include "armlab/common/error.hpp"
#include "armlab/controller/bus_master.hpp"
#include "armlab/controller/command_server.hpp"
#include "armlab/controller/control_core.hpp"
#include "armlab/controller/control_loop.hpp"
#include "armlab/controller/serial_port.hpp"
#include "armlab/io/sim_clock.hpp"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop.store(true);
}

// The token clients must prove (empty: none), from --token-file; one is required off loopback.
std::string listen_token(const armlab::Endpoint& ep, const std::string& token_file) {
  if (token_file.empty()) {
    if (!armlab::is_loopback(ep.host)) {
      throw armlab::ConfigError(
          "--listen " + ep.host + ":" + std::to_string(ep.port) +
          " is not a loopback address: clients from other machines must authenticate, so give "
          "--token-file (README, 'On the real arm')");
    }
    return {};
  }
  return armlab::auth::read_token_file(token_file, "--token-file");
}
// What the command line gives.
struct Options {
  std::string config_path = armlab::default_config_path().string();
  std::string port_path = "/dev/ttyDXL";
  std::uint32_t baud = 0;
  std::string listen = "127.0.0.1:0";
  double rate = 0;
  bool no_realtime = false;
  std::string token_file;
  std::string lockstep;
  armlab::controller::ServerLimits server;
  double hello_deadline = 1.0;      // [s]
  double reserved_lifetime = 10.0;  // [s]
  double commander_stall = 2.0;     // [s]
  double commander_silence = 3.0;   // [s]
};

// [s] -> ms, as the server keeps them.
std::chrono::milliseconds ms(double seconds) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(seconds * 1000.0 + 0.5));
}

// The session options: each a number with its default shown and its range checked.
template <typename T, typename Bound>
void add_limit(CLI::App& app, const std::string& name, T& value, const std::string& help, Bound low,
               Bound high) {
  app.add_option(name, value, help)->capture_default_str()->check(CLI::Range(low, high));
}

void add_session_options(CLI::App& app, Options& o) {
  add_limit(app, "--max-clients", o.server.max_clients,
            "Sessions past Hello at once (observers and the commander)", 1, 256);
  add_limit(app, "--waiting-sessions", o.server.max_waiting,
            "Connections waiting for their Hello (and authentication) at once, in a pool of "
            "their own that never takes a place past Hello; when full, a new connection takes "
            "the place of the oldest waiting one",
            1, 1024);
  add_limit(app, "--hello-deadline", o.hello_deadline,
            "Seconds a connection has to complete Hello (and authentication) before it is closed",
            0.05, 60.0);
  add_limit(app, "--reserved-sessions", o.server.reserved,
            "Places past Hello kept for stopping the arm when every --max-clients place is "
            "taken: such a session may only send EmergencyStop, ResetEmergencyStop, Heartbeat "
            "and SetStreamRate, and is closed after --reserved-lifetime",
            0, 64);
  add_limit(app, "--reserved-lifetime", o.reserved_lifetime,
            "Seconds a session in a reserved place is kept", 0.5, 3600.0);
  add_limit(app, "--commander-stall", o.commander_stall,
            "Seconds the commander's output may stay undrained (it stopped reading its socket) "
            "before it loses the command lock and the arm stops and holds",
            0.1, 600.0);
  add_limit(app, "--commander-silence", o.commander_silence,
            "Seconds the commander may send nothing (heartbeats included) before it loses the "
            "command lock (motion already stops after the config's watchdog_timeout)",
            0.1, 600.0);
}

armlab::controller::ServerLimits server_limits(const Options& o) {
  armlab::controller::ServerLimits l = o.server;
  l.hello_deadline = ms(o.hello_deadline);
  l.reserved_lifetime = ms(o.reserved_lifetime);
  l.commander_stall = ms(o.commander_stall);
  l.commander_silence = ms(o.commander_silence);
  return l;
}

void add_options(CLI::App& app, Options& o) {
  app.add_option("--config", o.config_path,
                 "Arm description (YAML): servos, joints, limits, controller settings")
      ->capture_default_str();
  app.add_option("--port", o.port_path,
                 "Serial port of the servo bus (U2D2, or armlab-hil's pty link)")
      ->capture_default_str();
  app.add_option("--baud", o.baud,
                 "Bus baud rate in bit/s, e.g. 1000000, 2000000, 3000000, 4000000 or any rate the "
                 "adapter takes (default: the config's bus.baud_rate)")
      ->check(CLI::Range(1200U, 10000000U));
  app.add_option("--listen", o.listen,
                 "Command server address HOST:PORT; port 0 picks a free port (printed)")
      ->capture_default_str();
  app.add_option("--token-file", o.token_file,
                 "File holding the shared token (its first line, at least 16 characters) every "
                 "client must prove by HMAC-SHA256 over a per-session challenge; required when "
                 "--listen is not a loopback address");
  app.add_option("--rate", o.rate,
                 "Control loop rate in Hz (default: the config's controller.rate); at most what "
                 "the bus carries at its baud rate (one state read and one goal write a cycle)")
      ->check(CLI::Range(1.0, 5000.0));
  app.add_flag("--no-realtime", o.no_realtime,
               "Do not ask for SCHED_FIFO priority, memory locking and CPU pinning (by default "
               "they are tried, "
               "with a warning when refused)");
  app.add_option("--lockstep", o.lockstep,
                 "Run on the simulated clock armlab-hil --lockstep made at this path instead of "
                 "the monotonic clock: the loop waits for the emulator's time, which moves only "
                 "when every program waits (evaluation runs; never on the arm)");
  add_session_options(app, o);
}

// The arm description with the command line's baud rate and loop rate. Throws ConfigError.
armlab::ArmConfig load_config(const Options& o) {
  armlab::ArmConfig config = armlab::load_arm_config(o.config_path);
  if (o.baud != 0) config.bus.baud_rate = o.baud;
  if (o.rate > 0) {
    const std::string too_fast = armlab::controller::rate_limit_error(config, o.rate, "--rate");
    if (!too_fast.empty()) throw armlab::ConfigError(too_fast);
    config.controller.rate = o.rate;
  }
  return config;
}

// The serial port; in lockstep every byte written is tallied for the emulator, which waits
// for them before it moves the clock.
std::unique_ptr<armlab::controller::SerialPort> open_serial(const Options& o,
                                                            const armlab::ArmConfig& config,
                                                            armlab::io::SimClock* sim) {
  auto serial = std::make_unique<armlab::controller::SerialPort>(o.port_path, config.bus.baud_rate);
  if (sim != nullptr) {
    serial->set_write_tally(
        [](void* c, std::size_t n) noexcept {
          static_cast<armlab::io::SimClock*>(c)->bus_written(n);
        },
        sim);
  }
  if (!serial->low_latency()) {
    spdlog::warn(
        "{}: no low-latency mode (a pty, or a driver without it); for a U2D2 set its "
        "latency_timer to 1 ms",
        o.port_path);
  }
  return serial;
}

// Configures the servos, runs the loop and the command server until SIGINT or SIGTERM.
void run(const Options& o) {
  armlab::ArmConfig config = load_config(o);
  const armlab::Endpoint ep = armlab::parse_endpoint(o.listen, "--listen", true);
  std::string token = listen_token(ep, o.token_file);
  std::unique_ptr<armlab::io::SimClock> sim;
  if (!o.lockstep.empty()) {
    sim = armlab::io::SimClock::attach(o.lockstep);
    config.controller.read_timeout = std::max(
        config.controller.read_timeout,
        std::chrono::duration<double>(armlab::controller::SimulatedClock::kReplyWallTimeout)
            .count());
  }
  const auto serial = open_serial(o, config, sim.get());
  armlab::controller::BusMaster bus(*serial, config);
  armlab::controller::ControlCore core(config, bus);
  core.configure();
  spdlog::info("configured {} servos at {} bit/s; loop at {} Hz", config.servos.size(),
               config.bus.baud_rate, config.controller.rate);
  armlab::controller::LoopOptions options;
  options.realtime = !o.no_realtime && !sim;  // simulated time has no deadlines to keep
  std::unique_ptr<armlab::controller::SimulatedClock> simulated;
  if (sim) {
    simulated = std::make_unique<armlab::controller::SimulatedClock>(*sim);
    spdlog::info("lockstep: on the simulated clock of {}", o.lockstep);
  }
  armlab::controller::ControlLoop loop(core, options, simulated.get());
  loop.start();
  for (const std::string& w : loop.warnings()) spdlog::warn("{}", w);
  armlab::controller::CommandServer server(config, loop, ep.host, ep.port, server_limits(o),
                                           std::move(token));
  if (!o.token_file.empty())
    spdlog::info("clients authenticate with the token of {}", o.token_file);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGPIPE, SIG_IGN);
  std::cout << "armlab-controller: listening " << ep.host << ":" << server.port() << std::endl;
  while (!g_stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  server.stop();
  loop.stop();
  std::cout << "armlab-controller: stopped" << std::endl;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "armlab-controller: reads the RX200's Dynamixel servos at a fixed rate, executes joint\n"
      "trajectories within the arm's limits, and takes armlab.controller.v1 commands over TCP.\n"
      "Prints 'armlab-controller: listening HOST:PORT' once the servos are configured.\n"
      "An emergency stop is taken from any session past Hello, with the command lock or not\n"
      "(on a loopback --listen even before Hello), and latches until ResetEmergencyStop\n"
      "(armlab-host estop / reset-estop; docs/command_protocol.md)."};
  Options options;
  add_options(app, options);
  CLI11_PARSE(app, argc, argv);
  try {
    run(options);
  } catch (const armlab::Error& e) {
    std::cerr << "armlab-controller: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
