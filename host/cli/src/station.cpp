// armlab-host station: the control station in the browser (host/include/armlab/host/station).
#include "armlab/host/station/station.hpp"

#include <pthread.h>

#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "armlab/common/auth.hpp"
#include "armlab/common/endpoint.hpp"
#include "armlab/common/error.hpp"
#include "armlab/common/workspace.hpp"
#include "registry.hpp"

namespace armlab::host::cli {

namespace {

struct StationArgs {
  std::string listen = "127.0.0.1:8080";
  std::string access_token_file;
  std::string camera;
  std::string hil;
  std::string calibration;
  std::string board = workspace::default_board_path().string();
  std::string colours;
  std::string teach_dir = ".";
  double stream_rate = 50;
  std::vector<std::string> allow_hosts;  // Host names beside the station's own addresses
};

int run_station(const GlobalOptions& g, const StationArgs& a) {
  station::StationOptions o;
  o.config = load_arm_config(g.config_path);
  o.listen = a.listen;
  if (!a.access_token_file.empty())
    o.access_token = auth::read_token_file(a.access_token_file, "--access-token-file");
  o.controller = g.controller;
  if (!g.token_file.empty())
    o.controller_token = auth::read_token_file(g.token_file, "--token-file");
  o.camera = a.camera;
  o.hil = a.hil;
  o.calibration = a.calibration;
  o.board = a.board;
  o.colours = a.colours;
  o.teach_dir = a.teach_dir;
  o.stream_rate = a.stream_rate;
  o.http.hosts = a.allow_hosts;
  if (!std::filesystem::is_directory(o.teach_dir))
    throw Error("--teach-dir " + a.teach_dir + ": not a folder");
  // SIGINT and SIGTERM end the station: blocked in every thread, taken by one.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  station::Station s(std::move(o));
  const Endpoint ep = parse_endpoint(a.listen, "--listen", true);
  std::cout << "armlab-host station: http://" << ep.host << ":" << s.port() << "/" << std::endl;
  std::thread waiter([&] {
    int sig = 0;
    sigwait(&signals, &sig);
    s.stop();
  });
  s.run();
  // Ended without a signal (the server failed): wake the waiter.
  pthread_kill(waiter.native_handle(), SIGTERM);
  waiter.join();
  return 0;
}

}  // namespace

void register_station_command(Registry& r) {
  const GlobalOptions& g = r.globals();
  auto a = std::make_shared<StationArgs>();
  auto* c = r.add("station",
                  "The control station: serve the page (live views, joints, jog, teach, click to "
                  "grab/drop, contests, emergency stop) on --listen until SIGINT/SIGTERM",
                  [a, &g] { return run_station(g, *a); });
  c->add_option("--listen", a->listen,
                "HOST:PORT to serve on (port 0 picks a free one, printed); off loopback it needs "
                "--access-token-file")
      ->capture_default_str();
  c->add_option("--access-token-file", a->access_token_file,
                "File whose first line is the token every request must carry (Authorization: "
                "Bearer, or ?token= once)");
  c->add_option("--camera", a->camera, "RGB-D frames from HOST:PORT (armlab-hil --camera)")
      ->required();
  c->add_option("--hil", a->hil,
                "armlab-hil control HOST:PORT: the twin's panel (move the arm by hand, set a "
                "contest's board) and contest scores from its ground truth");
  c->add_option("--calibration", a->calibration,
                "Camera calibration YAML (calibrate --out); default: from the first frame's tags");
  c->add_option("--board", a->board, "Board description (YAML)")->capture_default_str();
  c->add_option("--colours", a->colours, "Colour model YAML (default config/vision.yaml)");
  c->add_option("--teach-dir", a->teach_dir, "Folder where taught recordings are saved")
      ->capture_default_str();
  c->add_option("--stream-rate", a->stream_rate, "State events per second")
      ->check(CLI::Range(1.0, 200.0))
      ->capture_default_str();
  c->add_option("--allow-host", a->allow_hosts,
                "A Host name the station answers to beside loopback names, the listen address and "
                "the address a client reached (a DNS name of the lab PC); repeatable; other Host "
                "headers get 421")
      ->allow_extra_args(false);
  c->footer(
      "Limits (docs/station.md): headers 16 KiB within 5 s, a body 64 KiB (413 before it is "
      "read) within 5 s, 256 connections waiting, 8 event streams (503 beyond), JSON 32 levels "
      "deep; a POST's Origin must be this page's and a command's body application/json (415); "
      "the emergency stop has a thread of its own.");
  r.finite(c).value("--stream-rate", a->stream_rate);
}

}  // namespace armlab::host::cli
