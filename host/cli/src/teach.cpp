// Teach and repeat, and the joint recordings: record, plot, teach, repeat.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "arm_session.hpp"
#include "armlab/common/error.hpp"
#include "armlab/host/cli/plot.hpp"
#include "armlab/host/motion/teach_file.hpp"
#include "controller.pb.h"
#include "registry.hpp"

namespace armlab::host::cli {

namespace {

namespace pb = armlab::controller::v1;
using json = nlohmann::json;

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop.store(true);
}

struct RecordArgs {
  std::string path;
  double seconds = 0;  // 0: until stopped
  double rate = 50;    // [Hz]
};

int run_record(const GlobalOptions& g, const RecordArgs& a) {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  ArmSession session(g, "armlab-host record", false);
  ControllerClient& c = session.client;
  c.set_stream_rate(a.rate);
  std::ofstream out(a.path);
  if (!out) throw Error(a.path + ": cannot write");
  pb::JointState s = c.next_state(std::chrono::milliseconds(2000));
  out << "t";
  for (const auto& j : s.joints()) out << "," << j.name();
  out << "\n";
  const std::int64_t t0 = s.stamp_ns();
  std::int64_t last = -1;
  std::size_t rows = 0;
  while (!g_stop.load() &&
         (a.seconds <= 0 || static_cast<double>(s.stamp_ns() - t0) * 1e-9 < a.seconds)) {
    if (s.stamp_ns() != last) {
      last = s.stamp_ns();
      out << std::setprecision(6) << static_cast<double>(s.stamp_ns() - t0) * 1e-9;
      for (const auto& j : s.joints()) out << "," << std::setprecision(6) << j.position();
      out << "\n";
      ++rows;
    }
    try {
      s = c.next_state(std::chrono::milliseconds(500));
    } catch (const IoError& e) {
      if (!c.connected()) {  // the controller went away: keep what we have
        spdlog::warn("record: {}; keeping the {} samples recorded", e.what(), rows);
        break;
      }
    }
  }
  out.flush();
  std::cout << (g.json ? json{{"recorded", a.path}, {"samples", rows}}.dump()
                       : "recorded " + std::to_string(rows) + " samples to " + a.path)
            << std::endl;
  return 0;
}

void add_record_plot(Registry& r) {
  const GlobalOptions& g = r.globals();
  auto a = std::make_shared<RecordArgs>();
  auto* record = r.add(
      "record", "Record the joint angles to CSV (as an observer) until SIGINT/SIGTERM or --seconds",
      [a, &g] { return run_record(g, *a); });
  record->add_option("file", a->path, "CSV file to write: t,<joint>,... [s, rad]")->required();
  record->add_option("--seconds", a->seconds, "Stop after this long (0 = until stopped)")
      ->check(CLI::Range(0.0, 86400.0));
  record->add_option("--rate", a->rate, "Samples per second")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  r.finite(record).value("--seconds", a->seconds).value("--rate", a->rate);
  auto files = std::make_shared<std::pair<std::string, std::string>>();  // csv, png
  auto* plot = r.add("plot", "Plot a recording's joint angles against time as PNG", [files, &g] {
    const auto& [csv, png] = *files;
    const JointRecording rec = read_recording(csv);
    plot_recording(rec, png);
    std::cout << (g.json ? json{{"plot", png}, {"samples", rec.time.size()}}.dump()
                         : "plotted " + std::to_string(rec.time.size()) + " samples to " + png)
              << "\n";
    return 0;
  });
  plot->add_option("csv", files->first, "Recording from 'record'")->required();
  plot->add_option("png", files->second, "PNG to write")->required();
}

// Teach mode: torque off, and standard input's commands record the arm's pose by hand.
int run_teach(const GlobalOptions& g, const std::string& path) {
  ArmSession s(g);
  s.client.set_torque(false);
  std::vector<TeachStep> steps;
  std::cout << "teach: torque off; move the arm by hand. 'w' = waypoint, 'open' / 'close' = "
               "gripper, 'q' = save"
            << std::endl;
  std::string line;
  while (std::getline(std::cin, line)) {
    if (line == "q" || line == "quit" || line == "save") break;
    if (line == "w" || line == "waypoint") {
      TeachStep step{TeachStep::Kind::kWaypoint,
                     present_joints(s.client, s.config.arm_joint_count())};
      const auto index = std::count_if(steps.begin(), steps.end(), [](const TeachStep& t) {
        return t.kind == TeachStep::Kind::kWaypoint;
      });
      std::cout << "teach: waypoint " << index << ":";
      for (const double v : step.waypoint)
        std::cout << " " << std::fixed << std::setprecision(4) << v;
      std::cout << std::endl;
      steps.push_back(std::move(step));
    } else if (line == "open" || line == "close") {
      steps.push_back({line == "open" ? TeachStep::Kind::kOpen : TeachStep::Kind::kClose, {}});
      std::cout << "teach: gripper " << line << std::endl;
    } else if (!line.empty()) {
      std::cout << "teach: '" << line << "' is not a command (w, open, close, q)" << std::endl;
    }
  }
  if (steps.empty()) throw Error("teach: nothing recorded; " + path + " not written");
  save_teach(path, s.config, steps);
  std::cout << (g.json ? json{{"teach", path}, {"steps", steps.size()}}.dump()
                       : "teach: saved " + std::to_string(steps.size()) + " steps to " + path)
            << std::endl;
  return 0;
}

int run_repeat(const GlobalOptions& g, const std::string& path, int cycles) {
  ArmSession s(g);
  const std::vector<TeachStep> steps = load_teach(path, s.config);
  torque_on_if_off(s.client);
  for (int k = 1; k <= cycles; ++k) {
    std::cout << "repeat: cycle " << k << " of " << cycles << std::endl;
    for (std::size_t i = 0; i < steps.size(); ++i) {
      const TeachStep& step = steps[i];
      if (step.kind == TeachStep::Kind::kWaypoint) {
        const int rc = move_to(s, step.waypoint, g.json, "waypoint " + std::to_string(i));
        if (rc != 0) return rc;
        continue;
      }
      if (step.kind == TeachStep::Kind::kOpen)
        s.client.gripper_open();
      else
        s.client.gripper_close();
      std::cout << "repeat: gripper " << to_string(step.kind) << std::endl;
      std::this_thread::sleep_for(std::chrono::milliseconds(600));  // the fingers' travel
    }
  }
  return 0;
}

void add_teach_repeat(Registry& r) {
  const GlobalOptions& g = r.globals();
  auto teach_path = std::make_shared<std::string>();
  auto* teach = r.add("teach",
                      "Teach mode: torque off; on standard input 'w' records a "
                      "waypoint, 'open'/'close' a gripper event, 'q' saves",
                      [teach_path, &g] { return run_teach(g, *teach_path); });
  teach->add_option("file", *teach_path, "YAML file to write")->required();
  struct RepeatArgs {
    std::string path;
    int cycles = 1;
  };
  auto a = std::make_shared<RepeatArgs>();
  auto* repeat =
      r.add("repeat", "Replay a teach recording with torque on, through time-parameterised moves",
            [a, &g] { return run_repeat(g, a->path, a->cycles); });
  repeat->add_option("file", a->path, "YAML file from 'teach'")->required();
  repeat->add_option("--cycles", a->cycles, "How many times")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
}

}  // namespace

void register_teach_commands(Registry& r) {
  add_record_plot(r);
  add_teach_repeat(r);
}

}  // namespace armlab::host::cli
