// The operations on the whole cell (arm, camera, detector: task/cell.hpp): the camera's
// calibration from a frame taken at the look pose, click to grab/drop, and the contests
// (look, plan, pick, place, verify until the goal holds or the time is up), scored from the
// twin's truth when there is a twin. The cell's waits are the host clock's.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/contests.hpp"
#include "armlab/host/clients/controller_client.hpp"
#include "armlab/host/ops/hooks.hpp"
#include "armlab/host/score/score.hpp"
#include "armlab/host/task/cell.hpp"
#include "armlab/host/task/click.hpp"
#include "armlab/host/task/contest_plan.hpp"
#include "armlab/host/task/reach.hpp"
#include "armlab/host/task/sequencer.hpp"

namespace armlab::host::ops {

// What the cell is made of, as a user names it.
struct CellSetup {
  std::string camera;             // HOST:PORT of the RGB-D stream (armlab-hil --camera)
  std::filesystem::path board;    // board YAML
  std::filesystem::path colours;  // colour model YAML; empty: config/vision.yaml
};

// The cell's options without a calibration (the approach 40 mm above a block).
[[nodiscard]] task::CellOptions cell_options(const CellSetup& setup);

// The arm to the look pose, still, one frame, the board's tags: the extrinsics. Throws
// IoError when no frame comes, Error when too few tags are seen.
[[nodiscard]] vision::Calibration calibrate_at_look_pose(ControllerClient& c,
                                                         const ArmConfig& config,
                                                         const task::CellOptions& options,
                                                         const Hooks& hooks = {});

struct ClickRequest {
  cv::Point2d grab;                 // [px] the block to pick, in the look pose's frame
  std::optional<cv::Point2d> drop;  // [px] where to put it; none: pick only
};

// `options` calibrated. Throws Error when no block is under the grab pixel.
[[nodiscard]] task::ClickResult click(ControllerClient& c, const ArmConfig& config,
                                      const task::CellOptions& options, const ClickRequest& req,
                                      const Hooks& hooks = {});
[[nodiscard]] bool succeeded(const task::ClickResult& r, const ClickRequest& req) noexcept;
// {ok, block, picked, placed, from_mm, opening_mm, why[, to_mm]}
[[nodiscard]] nlohmann::json to_json(const task::ClickResult& r, const ClickRequest& req);
// "click: picked the red large at (...) mm; placed it on (...) mm"
[[nodiscard]] std::string to_text(const task::ClickResult& r);

struct ContestRequest {
  contest::Contest contest = contest::Contest::kPickNSort;
  int level = 1;
  double budget = 0;  // [s] 0: the contest's time limit
  int blocks = 0;     // to the sky: how many to stack (0: all it can)
  std::string hil;    // armlab-hil's control HOST:PORT, to score from its truth; empty: none
};

// What is decided before the run: the plan's options, to the sky's tower, the time budget.
struct ContestPlanned {
  task::PlanOptions plan;
  std::optional<task::StackBound> tower;  // to the sky only
  double time_budget = 0;                 // [s]
};

// Checks the level (Error naming it) and plans; to the sky sets the tower's approach in
// `options`.
[[nodiscard]] ContestPlanned plan_contest(const ArmConfig& config, task::CellOptions& options,
                                          const ContestRequest& req);
// "to-the-sky: the arm can build 9 cubes of 25 mm (...); stacking 9", and the pitches.
[[nodiscard]] std::vector<std::string> tower_text(const ContestPlanned& p);

struct ContestResult {
  task::RunReport report;
  std::optional<task::ScoreReport> score;  // with a twin
  vision::Calibration calibration;         // the cell's at the end (recalibrations stay)
};

// Runs the plan on the calibrated cell; `listener` hears each event as it happens. The
// operator's stop (Hooks) ends the run at its next step.
[[nodiscard]] ContestResult run_contest(ControllerClient& c, const ArmConfig& config,
                                        const task::CellOptions& options, const ContestRequest& req,
                                        const ContestPlanned& planned, const Hooks& hooks,
                                        const task::Sequencer::Listener& listener);
// task::to_json's report with ok (the goal met) and the score.
[[nodiscard]] nlohmann::json to_json(const ContestRequest& req, const ContestResult& r);
// "pick-n-sort level 1: goal met in 93.2 s; 3 places, 0 missed grasps, ..."
[[nodiscard]] std::string to_text(const ContestRequest& req, const task::RunReport& r);

}  // namespace armlab::host::ops
