// The tasks end to end: contest NAME --level L (look, plan, pick, place, verify, with step
// lines or JSON events as they happen) and click U V [U2 V2] (grab the block a pixel shows,
// drop it where a second pixel points).
#include <spdlog/spdlog.h>

#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "arm_session.hpp"
#include "armlab/common/contests.hpp"
#include "armlab/host/ops/cell_ops.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "registry.hpp"

namespace armlab::host::cli {

namespace {

using json = nlohmann::json;

struct ContestArgs {
  std::string name;
  int level = 1;
  std::string camera;       // HOST:PORT
  std::string calibration;  // YAML, or empty: calibrate from the camera first
  std::string board = workspace::default_board_path().string();
  std::string colours;
  double budget = 0;  // [s] 0: the contest's time limit
  int blocks = 0;     // to the sky: how many to stack (0: all)
  bool json = false;
  std::string hil;  // armlab-hil's control HOST:PORT: score from the twin's truth at the end
};

void print_event(const task::Event& e, bool as_json) {
  if (as_json) {
    std::cout << json{{"t", e.time}, {"event", e.kind}, {"text", e.text}}.dump() << std::endl;
    return;
  }
  std::cout << "[" << std::fixed << std::setprecision(1) << std::setw(6) << e.time << " s] "
            << std::left << std::setw(10) << e.kind << std::right << " " << e.text << std::endl;
}

// The cell's options from the command line, the calibration included (from the file, or
// from the tags with the arm at the look pose).
task::CellOptions cell_options(ArmSession& s, const ContestArgs& a) {
  task::CellOptions o = ops::cell_options({a.camera, a.board, a.colours});
  o.calibration = a.calibration.empty() ? ops::calibrate_at_look_pose(s.client, s.config, o)
                                        : vision::load_calibration(a.calibration);
  return o;
}

int run_contest(const GlobalOptions& g, const ContestArgs& a) {
  ops::ContestRequest req;
  req.contest = contest::parse_contest(a.name);
  req.level = a.level;
  req.budget = a.budget;
  req.blocks = a.blocks;
  req.hil = a.hil;
  contest::check_level(req.contest, req.level);
  const bool as_json = g.json || a.json;
  ArmSession s(g, "armlab-host contest");
  torque_on_if_off(s.client);
  task::CellOptions o = cell_options(s, a);
  const ops::ContestPlanned planned = ops::plan_contest(s.config, o, req);
  if (!as_json) {
    for (const std::string& line : ops::tower_text(planned)) std::cout << line << std::endl;
    std::cout << contest::to_string(req.contest) << " level " << a.level << ": time budget "
              << planned.time_budget << " s; camera at " << std::setprecision(3)
              << o.calibration.reprojection_rms << " px RMS from the tags" << std::endl;
  }
  const ops::ContestResult r =
      ops::run_contest(s.client, s.config, o, req, planned, {},
                       [&](const task::Event& e) { print_event(e, as_json); });
  if (as_json)
    std::cout << task::to_json(req.contest, a.level, r.report) << std::endl;
  else
    std::cout << ops::to_text(req, r.report) << std::endl;
  if (r.score) {
    if (as_json)
      std::cout << task::to_json(*r.score) << std::endl;
    else
      std::cout << task::to_text(*r.score) << std::flush;
  }
  return r.report.goal_met ? 0 : 3;
}

struct ClickArgs {
  ContestArgs cell;
  std::vector<double> pixels;  // U V [U2 V2]
};

int run_click(const GlobalOptions& g, const ClickArgs& a) {
  if (a.pixels.size() != 2 && a.pixels.size() != 4)
    throw Error("click: give U V (grab) or U V U2 V2 (grab and drop), not " +
                std::to_string(a.pixels.size()) + " numbers");
  const bool as_json = g.json || a.cell.json;
  ArmSession s(g, "armlab-host click");
  torque_on_if_off(s.client);
  ops::ClickRequest req{cv::Point2d(a.pixels[0], a.pixels[1]), std::nullopt};
  if (a.pixels.size() == 4) req.drop = cv::Point2d(a.pixels[2], a.pixels[3]);
  const task::ClickResult r = ops::click(s.client, s.config, cell_options(s, a.cell), req);
  if (as_json) {
    json j = ops::to_json(r, req);
    j.erase("ok");  // the command line's output as it was: the exit code says it
    std::cout << j.dump() << std::endl;
  } else {
    std::cout << ops::to_text(r) << std::endl;
  }
  return ops::succeeded(r, req) ? 0 : 3;
}

void add_cell_options(CLI::App* c, ContestArgs& a) {
  c->add_option("--camera", a.camera, "RGB-D frames from HOST:PORT (armlab-hil --camera)")
      ->required();
  c->add_option(
      "--calibration", a.calibration,
      "Camera calibration YAML (calibrate --out); default: calibrate from the tags first");
  c->add_option("--board", a.board, "Board description (YAML)")->capture_default_str();
  c->add_option("--colours", a.colours, "Colour model YAML (default config/vision.yaml)");
  c->add_flag("--json", a.json, "Events and the result as JSON lines");
}

}  // namespace

void register_task_commands(Registry& r) {
  const GlobalOptions& g = r.globals();
  auto a = std::make_shared<ContestArgs>();
  auto* c = r.add("contest",
                  "Run a contest end to end: look, plan, pick, place, verify, until the goal "
                  "holds or the time is up (contests: " +
                      contest::contest_names() + ")",
                  [a, &g] { return run_contest(g, *a); });
  c->add_option("name", a->name, "The contest")->required();
  c->add_option("--level", a->level, "Level 1..3 (to-the-sky: 1)")->capture_default_str();
  add_cell_options(c, *a);
  c->add_option("--hil", a->hil,
                "armlab-hil control HOST:PORT: score the result from the twin's ground truth");
  c->add_option("--budget", a->budget, "Time budget [s] (default: the contest's limit)")
      ->check(CLI::Range(0.0, 3600.0));
  c->add_option("--blocks", a->blocks, "to-the-sky: blocks to stack (default: all it can)")
      ->check(CLI::Range(0, 64));
  r.finite(c).value("--budget", a->budget);

  auto k = std::make_shared<ClickArgs>();
  auto* click = r.add("click",
                      "Click to grab / drop: pick the block pixel U V of the camera's image shows "
                      "(a frame taken with the arm at its look pose) and, with U2 V2, place it "
                      "where that pixel points: on the board, or on top of the block there",
                      [k, &g] { return run_click(g, *k); });
  click->add_option("pixels", k->pixels, "U V [U2 V2]: image pixels (column, row)")
      ->required()
      ->expected(2, 4);
  add_cell_options(click, k->cell);
  r.finite(click).values({"U", "V", "U2", "V2"}, k->pixels);
}

}  // namespace armlab::host::cli
