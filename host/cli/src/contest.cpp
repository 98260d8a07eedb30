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
#include "armlab/common/endpoint.hpp"
#include "armlab/host/clients/hil_client.hpp"
#include "armlab/host/task/cell.hpp"
#include "armlab/host/task/click.hpp"
#include "armlab/host/task/reach.hpp"
#include "armlab/host/score/score.hpp"
#include "armlab/host/task/sequencer.hpp"
#include "armlab/host/task/tower.hpp"
#include "armlab/host/vision/frame_source.hpp"
#include "hil.pb.h"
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

// The calibration from the file, or from a frame taken with the arm at the look pose.
vision::Calibration calibration_for(const ContestArgs& a, task::Cell& cell,
                                    const workspace::Board& board) {
  if (!a.calibration.empty()) return vision::load_calibration(a.calibration);
  cell.go_to_look_pose();
  vision::TwinFrameSource source(a.camera);
  const auto frame = source.next();
  if (!frame) throw IoError("camera " + a.camera + ": no frame to calibrate from");
  return vision::calibrate_extrinsics(frame->colour, board, frame->intrinsics);
}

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
  if (a.camera.empty()) throw Error("give --camera HOST:PORT (armlab-hil --camera)");
  task::CellOptions o;
  o.camera = a.camera;
  o.motion.approach_height = 0.04;
  o.board = workspace::load_board(a.board);
  o.colours = vision::load_colour_model(a.colours.empty() ? vision::default_colour_model_path()
                                                          : std::filesystem::path(a.colours));
  task::Cell uncalibrated(s.client, s.config, o);
  o.calibration = calibration_for(a, uncalibrated, o.board);
  return o;
}

// The points from the twin's ground truth, the run's own time used for the on-time bonus.
void print_score(contest::Contest c, const ContestArgs& a, const task::RunReport& r, bool as_json) {
  const Endpoint ep = parse_endpoint(a.hil, "--hil", false);
  HilClient hil(ep.host, ep.port);
  const task::ScoreReport score =
      task::score(c, a.level, hil.world(), r.elapsed, workspace::load_board(a.board));
  if (as_json)
    std::cout << task::to_json(score) << std::endl;
  else
    std::cout << task::to_text(score) << std::flush;
}

// To the sky: the tower's site and bound (task/tower.hpp), said before the run.
void plan_tower(const ArmConfig& config, const ContestArgs& a, bool as_json, task::CellOptions& o,
                task::PlanOptions& po) {
  const task::StackBound bound = task::plan_tower(config, a.blocks, o, po);
  if (!as_json)
    std::cout << "to-the-sky: the arm can build " << bound.blocks << " cubes of 25 mm (top "
              << bound.top * 1e3 << " mm, " << bound.distance * 1e3
              << " mm from the base, the last at pitch " << bound.pitch * 180 / kPi
              << " deg); stacking " << po.blocks << std::endl;
  if (!as_json && !po.tower_pitches.empty()) {
    std::cout << "to-the-sky: each place's pitch [deg], from the first:";
    for (double p : po.tower_pitches) std::cout << " " << std::lround(p * 180 / kPi);
    std::cout << std::endl;
  }
}

int run_contest(const GlobalOptions& g, const ContestArgs& a) {
  const contest::Contest c = contest::parse_contest(a.name);
  contest::check_level(c, a.level);
  const bool as_json = g.json || a.json;
  ArmSession s(g, "armlab-host contest");
  torque_on_if_off(s.client);
  task::CellOptions o = cell_options(s, a);
  task::PlanOptions po;
  po.fingers = task::finger_shape(s.config);
  po.blocks = a.blocks;
  if (c == contest::Contest::kToTheSky) plan_tower(s.config, a, as_json, o, po);
  const vision::Calibration& cal = o.calibration;
  task::Cell calibrated(s.client, s.config, o);
  task::WorldModel model(o.board);
  const auto plan = task::make_plan(c, a.level, o.board, po);
  task::RunOptions ro;
  ro.time_budget = a.budget > 0 ? a.budget : contest::time_limit(c);
  if (!as_json)
    std::cout << contest::to_string(c) << " level " << a.level << ": time budget " << ro.time_budget
              << " s; camera at " << std::setprecision(3) << cal.reprojection_rms
              << " px RMS from the tags" << std::endl;
  task::Sequencer seq(calibrated, model, *plan, ro,
                      [&](const task::Event& e) { print_event(e, as_json); });
  const task::RunReport r = seq.run();
  if (as_json) {
    std::cout << task::to_json(c, a.level, r) << std::endl;
  } else {
    std::cout << contest::to_string(c) << " level " << a.level << ": "
              << (r.goal_met ? "goal met" : "goal not met") << " in " << std::setprecision(1)
              << r.elapsed << " s; " << r.moves << " places, " << r.misses << " missed grasps, "
              << r.off_target << " off target, " << r.given_up << " given up" << std::endl;
  }
  if (!a.hil.empty()) print_score(c, a, r, as_json);
  return r.goal_met ? 0 : 3;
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
  task::Cell cell(s.client, s.config, cell_options(s, a.cell));
  std::optional<cv::Point2d> drop;
  if (a.pixels.size() == 4) drop = cv::Point2d(a.pixels[2], a.pixels[3]);
  const task::ClickResult r =
      task::click_grab_drop(cell, cv::Point2d(a.pixels[0], a.pixels[1]), drop);
  if (as_json) {
    json j{{"block", r.block},
           {"from_mm", {r.from.x() * 1e3, r.from.y() * 1e3, r.from.z() * 1e3}},
           {"picked", r.picked},
           {"placed", r.placed},
           {"opening_mm", r.opening * 1e3},
           {"why", r.why}};
    if (r.placed)
      j["to_mm"] = {r.to.surface.x() * 1e3, r.to.surface.y() * 1e3, r.to.surface.z() * 1e3};
    std::cout << j.dump() << std::endl;
  } else {
    std::cout << "click: " << (r.picked ? "picked" : "missed") << " the " << r.block << " at "
              << task::mm_xyz(r.from);
    if (r.placed) std::cout << "; placed it on " << task::mm_xyz(r.to.surface);
    if (!r.why.empty()) std::cout << " (" << r.why << ")";
    std::cout << std::endl;
  }
  return r.picked && (r.placed || !drop) ? 0 : 3;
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
