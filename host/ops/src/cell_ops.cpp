#include "armlab/host/ops/cell_ops.hpp"

#include <cmath>
#include <sstream>

#include "armlab/common/endpoint.hpp"
#include "armlab/common/workspace.hpp"
#include "armlab/host/clients/hil_client.hpp"
#include "armlab/host/task/finger_room.hpp"
#include "armlab/host/task/tower.hpp"
#include "armlab/host/task/world_model.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "armlab/host/vision/colour_model.hpp"
#include "armlab/host/vision/frame_source.hpp"
#include "hil.pb.h"

namespace armlab::host::ops {

using json = nlohmann::json;

task::CellOptions cell_options(const CellSetup& setup) {
  if (setup.camera.empty()) throw Error("give --camera HOST:PORT (armlab-hil --camera)");
  task::CellOptions o;
  o.camera = setup.camera;
  o.motion.approach_height = 0.04;
  o.board = workspace::load_board(setup.board);
  o.colours = vision::load_colour_model(setup.colours.empty() ? vision::default_colour_model_path()
                                                              : setup.colours);
  return o;
}

vision::Calibration calibrate_at_look_pose(ControllerClient& c, const ArmConfig& config,
                                           const task::CellOptions& options, const Hooks& hooks) {
  hooks.check("calibrate");
  torque_on_if_off(c);
  task::Cell cell(c, config, options, hooks.progress);
  cell.go_to_look_pose();
  cell.wait_until_still();
  vision::TwinFrameSource source(options.camera);
  const auto frame = source.next();
  if (!frame) throw IoError("camera " + options.camera + ": no frame to calibrate from");
  return vision::calibrate_extrinsics(frame->colour, options.board, frame->intrinsics);
}

task::ClickResult click(ControllerClient& c, const ArmConfig& config,
                        const task::CellOptions& options, const ClickRequest& req,
                        const Hooks& hooks) {
  hooks.check("click");
  torque_on_if_off(c);
  task::Cell cell(c, config, options, hooks.progress);
  return task::click_grab_drop(cell, req.grab, req.drop);
}

bool succeeded(const task::ClickResult& r, const ClickRequest& req) noexcept {
  return r.picked && (r.placed || !req.drop);
}

json to_json(const task::ClickResult& r, const ClickRequest& req) {
  json out{{"ok", succeeded(r, req)},
           {"block", r.block},
           {"picked", r.picked},
           {"placed", r.placed},
           {"from_mm", {r.from.x() * 1e3, r.from.y() * 1e3, r.from.z() * 1e3}},
           {"opening_mm", r.opening * 1e3},
           {"why", r.why}};
  if (r.placed)
    out["to_mm"] = {r.to.surface.x() * 1e3, r.to.surface.y() * 1e3, r.to.surface.z() * 1e3};
  return out;
}

std::string to_text(const task::ClickResult& r) {
  std::string s = "click: " + std::string(r.picked ? "picked" : "missed") + " the " + r.block +
                  " at " + task::mm_xyz(r.from);
  if (r.placed) s += "; placed it on " + task::mm_xyz(r.to.surface);
  if (!r.why.empty()) s += " (" + r.why + ")";
  return s;
}

ContestPlanned plan_contest(const ArmConfig& config, task::CellOptions& options,
                            const ContestRequest& req) {
  contest::check_level(req.contest, req.level);
  ContestPlanned p;
  p.plan.fingers = task::finger_shape(config);
  p.plan.blocks = req.blocks;
  if (req.contest == contest::Contest::kToTheSky)
    p.tower = task::plan_tower(config, req.blocks, options, p.plan);
  p.time_budget = req.budget > 0 ? req.budget : contest::time_limit(req.contest);
  return p;
}

std::vector<std::string> tower_text(const ContestPlanned& p) {
  std::vector<std::string> lines;
  if (!p.tower) return lines;
  std::ostringstream s;
  s << "to-the-sky: the arm can build " << p.tower->blocks << " cubes of 25 mm (top "
    << p.tower->top * 1e3 << " mm, " << p.tower->distance * 1e3
    << " mm from the base, the last at pitch " << p.tower->pitch * 180 / kPi << " deg); stacking "
    << p.plan.blocks;
  lines.push_back(s.str());
  if (p.plan.tower_pitches.empty()) return lines;
  std::ostringstream t;
  t << "to-the-sky: each place's pitch [deg], from the first:";
  for (const double a : p.plan.tower_pitches) t << " " << std::lround(a * 180 / kPi);
  lines.push_back(t.str());
  return lines;
}

namespace {

task::ScoreReport score_from_twin(const ContestRequest& req, const workspace::Board& board,
                                  double elapsed) {
  const Endpoint ep = parse_endpoint(req.hil, "--hil", false);
  HilClient hil(ep.host, ep.port);
  return task::score(req.contest, req.level, hil.world(), elapsed, board);
}

}  // namespace

ContestResult run_contest(ControllerClient& c, const ArmConfig& config,
                          const task::CellOptions& options, const ContestRequest& req,
                          const ContestPlanned& planned, const Hooks& hooks,
                          const task::Sequencer::Listener& listener) {
  hooks.check(std::string(contest::to_string(req.contest)));
  torque_on_if_off(c);
  task::Cell cell(c, config, options, hooks.progress);
  task::WorldModel model(options.board);
  const auto plan = task::make_plan(req.contest, req.level, options.board, planned.plan);
  task::RunOptions ro;
  ro.time_budget = planned.time_budget;
  ro.stop_requested = [&hooks] { return hooks.cancelled(); };
  task::Sequencer seq(cell, model, *plan, ro, listener);
  ContestResult r;
  r.report = seq.run();
  r.calibration = cell.calibration();
  if (!req.hil.empty()) r.score = score_from_twin(req, options.board, r.report.elapsed);
  return r;
}

json to_json(const ContestRequest& req, const ContestResult& r) {
  json out = json::parse(task::to_json(req.contest, req.level, r.report));
  out["ok"] = r.report.goal_met;
  if (r.score) out["score"] = json::parse(task::to_json(*r.score));
  return out;
}

std::string to_text(const ContestRequest& req, const task::RunReport& r) {
  std::ostringstream s;
  s.precision(1);
  s << std::fixed << contest::to_string(req.contest) << " level " << req.level << ": "
    << (r.goal_met ? "goal met" : "goal not met") << " in " << r.elapsed << " s; " << r.moves
    << " places, " << r.misses << " missed grasps, " << r.off_target << " off target, "
    << r.given_up << " given up";
  return s.str();
}

}  // namespace armlab::host::ops
