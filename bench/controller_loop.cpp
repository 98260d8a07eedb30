// controller_loop: how fast armlab-controller's loop runs against a paced armlab-hil.
//
// At 1 Mbps and 500 Hz, and at 4 Mbps and 2 kHz (the emulator pacing the bus at that rate in
// real time), it runs the controller three times for 10 s each (--quick: once for 2 s) with
// the waist swinging, and reports the controller's own LoopStatistics over each window:
// overruns, jitter, read timeouts, extra exchanges made and deferred; then the best and the
// median. Then it measures the latency from a trajectory command's arrival to its first goal
// on the bus (the controller's own figure).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/error.hpp"
#include "armlab/controller/bus_master.hpp"
#include "armlab/host/clients/controller_client.hpp"
#include "controller.pb.h"
#include "support/process.hpp"

namespace {

namespace pb = armlab::controller::v1;
using armlab::test::ChildProcess;
using armlab::test::TempDir;
using namespace std::chrono_literals;

struct Hil {
  TempDir dir;
  std::unique_ptr<ChildProcess> process;
  std::string link;
  explicit Hil(std::uint32_t baud) {
    link = dir.path() + "/ttyDXL";
    process = std::make_unique<ChildProcess>(
        ARMLAB_HIL_EXE,
        std::vector<std::string>{"--config", ARMLAB_SOURCE_DIR "/config/rx200.yaml", "--link", link,
                                 "--pace", "--realtime", "--baud", std::to_string(baud)});
    if (!process->wait_for_line("armlab-hil: control ", 10s))
      throw armlab::Error("armlab-hil did not start");
  }
};

struct Controller {
  std::unique_ptr<ChildProcess> process;
  std::uint16_t port = 0;
  Controller(const Hil& hil, std::uint32_t baud, double rate) {
    process = std::make_unique<ChildProcess>(
        ARMLAB_CONTROLLER_EXE,
        std::vector<std::string>{"--config", ARMLAB_SOURCE_DIR "/config/rx200.yaml", "--port",
                                 hil.link, "--baud", std::to_string(baud), "--rate",
                                 std::to_string(rate), "--listen", "127.0.0.1:0"});
    const auto l = process->wait_for_line("armlab-controller: listening ", 15s);
    if (!l)
      throw armlab::Error("armlab-controller did not start at " + std::to_string(rate) + " Hz:\n" +
                          process->output());
    port = static_cast<std::uint16_t>(std::stoi(l->substr(l->rfind(':') + 1)));
  }
};

struct Window {
  double rate = 0;
  std::uint64_t cycles = 0;
  std::uint64_t overruns = 0;
  double p50 = 0, p99 = 0, max = 0;  // [s] jitter over the controller's whole run
  double measured_rate = 0;
  std::uint64_t read_timeouts = 0;
  std::uint64_t extra = 0;     // extra exchanges (health, error bits, command steps) made
  std::uint64_t deferred = 0;  // cycles one waited for room
  std::uint64_t gave_way = 0;  // state reads replaced by an overdue one
  [[nodiscard]] double overrun_share() const {
    return cycles == 0 ? 1.0 : static_cast<double>(overruns) / static_cast<double>(cycles);
  }
};

// The waist swinging +-0.4 rad every 2 s while the window runs, so goals change every cycle.
void swing(armlab::host::ControllerClient& client, int i) {
  armlab::host::JointTrajectory t;
  t.joint_names = {"waist"};
  t.points.push_back({2.0, {0.4 * ((i % 2) != 0 ? 1.0 : -1.0)}, {}, {}});
  client.send_trajectory(t);
}

Window run_window(const Hil& hil, std::uint32_t baud, double rate, double seconds) {
  Controller c(hil, baud, rate);
  armlab::host::ControllerClient client("127.0.0.1", c.port, "bench", true);
  client.set_torque(true);  // goals are written every cycle only with torque on
  std::this_thread::sleep_for(500ms);
  const pb::ControllerStatus s0 = client.status();
  const auto t0 = std::chrono::steady_clock::now();
  int swings = 0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(seconds)) {
    swing(client, swings++);
    for (int k = 0; k < 20; ++k) {
      std::this_thread::sleep_for(100ms);
      (void)client.status();  // also the watchdog's sign of life
    }
  }
  const pb::ControllerStatus s1 = client.status();
  const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  Window w;
  w.rate = rate;
  w.cycles = s1.loop().cycles() - s0.loop().cycles();
  w.overruns = s1.loop().overruns() - s0.loop().overruns();
  w.p50 = s1.loop().jitter_p50();
  w.p99 = s1.loop().jitter_p99();
  w.max = s1.loop().jitter_max();
  w.measured_rate = static_cast<double>(w.cycles) / el;
  w.read_timeouts = s1.loop().read_timeouts() - s0.loop().read_timeouts();
  w.extra = s1.loop().extra_exchanges() - s0.loop().extra_exchanges();
  w.deferred = s1.loop().extra_deferred() - s0.loop().extra_deferred();
  w.gave_way = s1.loop().reads_given_way() - s0.loop().reads_given_way();
  return w;
}

void print(const Window& w) {
  std::printf(
      "  %6.0f Hz  measured %7.1f Hz  overruns %5llu of %6llu (%5.2f %%)  jitter p50 %6.1f us  "
      "p99 %6.1f us (%4.1f %% of the period)  max %7.1f us  read timeouts %llu  extra %llu, "
      "deferred %llu, reads given way %llu\n",
      w.rate, w.measured_rate, static_cast<unsigned long long>(w.overruns),
      static_cast<unsigned long long>(w.cycles), 100 * w.overrun_share(), w.p50 * 1e6, w.p99 * 1e6,
      100 * w.p99 * w.rate, w.max * 1e6, static_cast<unsigned long long>(w.read_timeouts),
      static_cast<unsigned long long>(w.extra), static_cast<unsigned long long>(w.deferred),
      static_cast<unsigned long long>(w.gave_way));
}

// Three windows at one rate: each printed, then the best and the median of the overrun
// share and of the jitter p99.
void repeat(const Hil& hil, std::uint32_t baud, double rate, double seconds, int runs) {
  std::vector<Window> ws;
  for (int r = 0; r < runs; ++r) {
    std::this_thread::sleep_for(300ms);  // the previous controller is gone for good
    ws.push_back(run_window(hil, baud, rate, seconds));
    print(ws.back());
  }
  std::vector<double> over;
  std::vector<double> p99;
  for (const Window& w : ws) {
    over.push_back(100 * w.overrun_share());
    p99.push_back(100 * w.p99 * w.rate);
  }
  std::sort(over.begin(), over.end());
  std::sort(p99.begin(), p99.end());
  std::printf(
      "  %.0f Hz over %d runs of %.0f s: overruns best %.2f %%, median %.2f %%; jitter p99 best "
      "%.1f %%, median %.1f %% of the period\n",
      rate, runs, seconds, over.front(), over[over.size() / 2], p99.front(), p99[p99.size() / 2]);
}

// The command line; false (with the usage printed) on anything else.
struct Args {
  double seconds = 10.0;
  int runs = 3;
  double rate_1m = 500;
  double rate_4m = 2000;
};

bool parse(int argc, char** argv, Args& args) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") {
      args.seconds = 2.0;
      args.runs = 1;
    } else if (a == "--rate-1m" && i + 1 < argc) {
      args.rate_1m = std::stod(argv[++i]);
    } else if (a == "--rate-4m" && i + 1 < argc) {
      args.rate_4m = std::stod(argv[++i]);
    } else if (a == "--seconds" && i + 1 < argc) {
      args.seconds = std::stod(argv[++i]);
    } else if (a == "--runs" && i + 1 < argc) {
      args.runs = std::stoi(argv[++i]);
    } else {
      std::fprintf(stderr,
                   "usage: controller_loop [--quick] [--rate-1m HZ] [--rate-4m HZ] [--seconds S] "
                   "[--runs N]\n");
      return false;
    }
  }
  return true;
}

// Latency from a trajectory command's arrival to its first goal on the bus, at 200 Hz.
void command_latency() {
  Hil hil(1000000);
  Controller c(hil, 1000000, 200);
  armlab::host::ControllerClient client("127.0.0.1", c.port, "bench", true);
  client.set_torque(true);
  std::vector<double> lat;
  for (int i = 0; i < 30; ++i) {
    armlab::host::JointTrajectory t;
    t.joint_names = {"waist"};
    t.points.push_back({0.5, {0.05 * ((i % 2) ? 1.0 : -1.0)}, {}, {}});
    client.send_trajectory(t);
    std::this_thread::sleep_for(60ms + std::chrono::milliseconds(i % 5));  // spread over the period
    lat.push_back(client.status().loop().command_latency());
  }
  std::sort(lat.begin(), lat.end());
  std::printf(
      "\n== trajectory command to first goal on the bus (200 Hz loop, 1 Mbps paced, %zu "
      "commands) ==\n",
      lat.size());
  std::printf(
      "  p50 %.2f ms  p90 %.2f ms  max %.2f ms  (one period is 5 ms: a command waits for the "
      "next cycle)\n",
      lat[lat.size() / 2] * 1e3, lat[lat.size() * 9 / 10] * 1e3, lat.back() * 1e3);
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (!parse(argc, argv, args)) return 2;
  try {
    armlab::ArmConfig config = armlab::load_arm_config(ARMLAB_SOURCE_DIR "/config/rx200.yaml");
    struct Bus {
      std::uint32_t baud;
      double rate;
    };
    for (const Bus& bus : {Bus{1000000, args.rate_1m}, Bus{4000000, args.rate_4m}}) {
      config.bus.baud_rate = bus.baud;
      const double wire_limit = armlab::controller::max_loop_rate(config);
      std::printf(
          "\n== controller loop against armlab-hil --pace --realtime at %u bit/s, the waist "
          "moving (wire-time limit %.0f Hz: %.0f %% of it) ==\n",
          bus.baud, wire_limit, 100 * bus.rate / wire_limit);
      Hil hil(bus.baud);
      repeat(hil, bus.baud, bus.rate, args.seconds, args.runs);
    }
    command_latency();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "controller_loop: %s\n", e.what());
    return 1;
  }
  return 0;
}
