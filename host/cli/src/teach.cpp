// Teach and repeat, and the joint recordings: record, plot, teach, repeat.
#include "armlab/host/ops/teach.hpp"

#include <spdlog/spdlog.h>

#include <atomic>
#include <condition_variable>
#include <csignal>
#include <deque>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "arm_session.hpp"
#include "armlab/common/error.hpp"
#include "armlab/host/cli/plot.hpp"
#include "armlab/host/clients/host_clock.hpp"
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

// Standard input's lines, read on a thread of their own and waited for on the host clock:
// in lockstep the simulated time goes on while a person (or a test) takes its time to type,
// so that the twin's arm can be moved by hand meanwhile.
class StdinLines {
 public:
  StdinLines() : shared_(std::make_shared<Shared>()) {
    // Detached: a getline that never returns (standard input left open) must not hold the
    // process at its end. The thread only kicks the clock, it never waits on it.
    std::thread([s = shared_] {
      std::string line;
      while (std::getline(std::cin, line)) s->push(std::move(line), false);
      s->push({}, true);
    }).detach();
  }
  // The next line; nullopt at the end of the input.
  std::optional<std::string> next() {
    std::unique_lock lock(shared_->mutex);
    while (shared_->lines.empty() && !shared_->eof)
      (void)clock::wait_for(lock, shared_->cv, shared_->waiters, std::chrono::seconds(60),
                            [&] { return !shared_->lines.empty() || shared_->eof; });
    if (shared_->lines.empty()) return std::nullopt;
    std::string line = std::move(shared_->lines.front());
    shared_->lines.pop_front();
    return line;
  }

 private:
  struct Shared {
    std::mutex mutex;
    std::condition_variable cv;
    std::vector<int> waiters;
    std::deque<std::string> lines;
    bool eof = false;
    void push(std::string line, bool end) {
      const std::lock_guard lock(mutex);
      if (end)
        eof = true;
      else
        lines.push_back(std::move(line));
      cv.notify_all();
      clock::kick(waiters);
    }
  };
  std::shared_ptr<Shared> shared_;
};

// Teach mode: torque off, and standard input's commands record the arm's pose by hand.
int run_teach(const GlobalOptions& g, const std::string& path) {
  ArmSession s(g);
  ops::TeachRecorder teach(s.client, s.config);
  teach.start();
  std::cout << "teach: torque off; move the arm by hand. 'w' = waypoint, 'open' / 'close' = "
               "gripper, 'q' = save"
            << std::endl;
  StdinLines input;
  while (const auto line = input.next()) {
    if (*line == "q" || *line == "quit" || *line == "save") break;
    if (*line == "w" || *line == "waypoint") {
      const std::size_t index = teach.waypoints();
      const TeachStep& step = teach.waypoint();
      std::cout << "teach: waypoint " << index << ":";
      for (const double v : step.waypoint)
        std::cout << " " << std::fixed << std::setprecision(4) << v;
      std::cout << std::endl;
    } else if (*line == "open" || *line == "close") {
      teach.gripper(*line == "open" ? TeachStep::Kind::kOpen : TeachStep::Kind::kClose);
      std::cout << "teach: gripper " << *line << std::endl;
    } else if (!line->empty()) {
      std::cout << "teach: '" << *line << "' is not a command (w, open, close, q)" << std::endl;
    }
  }
  teach.save(path);
  const std::size_t n = teach.steps().size();
  std::cout << (g.json ? json{{"teach", path},
                              {"steps", n},
                              {"recorded", ops::steps_json(teach.steps())}}
                             .dump()
                       : "teach: saved " + std::to_string(n) + " steps to " + path)
            << std::endl;
  return 0;
}

int run_repeat(const GlobalOptions& g, const std::string& path, int cycles) {
  ArmSession s(g);
  const std::vector<TeachStep> steps = load_teach(path, s.config);
  ops::Hooks hooks;
  if (!g.json)
    hooks.progress = [](const std::string& line) { std::cout << "repeat: " << line << std::endl; };
  const ops::RepeatResult r = ops::repeat(s.client, s.config, steps, cycles, hooks);
  if (g.json) std::cout << ops::to_json(r).dump() << std::endl;
  if (!r.succeeded && !g.json) std::cout << "repeat: " << r.reason << std::endl;
  return r.succeeded ? 0 : 3;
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
