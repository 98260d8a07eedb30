// host/ops without a controller: the stretched joint move, the pose solve, the hooks, and
// the results as both front ends render them.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>

#include "armlab/common/kinematics.hpp"
#include "armlab/host/ops/cell_ops.hpp"
#include "armlab/host/ops/hooks.hpp"
#include "armlab/host/ops/move.hpp"
#include "armlab/host/ops/pick_place.hpp"
#include "armlab/host/ops/teach.hpp"

namespace armlab::host::ops {
namespace {

ArmConfig rx200() {
  return load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
}

TEST(PlanJointMove, AtTheLimitsUnlessALongerDurationIsAsked) {
  const ArmConfig config = rx200();
  const std::vector<double> from{0, 0, 0, 0, 0}, goal{0.6, -0.3, 0.4, 0.2, -0.5};
  const TimedMove fast = plan_joint_move(config, from, goal);
  ASSERT_GT(fast.duration, 0);
  // Given a duration shorter than the limits allow, the move stays time-optimal
  const TimedMove same = plan_joint_move(config, from, goal, fast.duration / 2);
  EXPECT_DOUBLE_EQ(same.duration, fast.duration);
  // When stretched to three times as long
  const double k = 3;
  const TimedMove slow = plan_joint_move(config, from, goal, k * fast.duration);
  // Then the path is the same, its times k times later, its velocities k times smaller
  ASSERT_EQ(slow.trajectory.points.size(), fast.trajectory.points.size());
  EXPECT_NEAR(slow.duration, k * fast.duration, 1e-12);
  EXPECT_DOUBLE_EQ(slow.lower_bound, fast.lower_bound);
  for (std::size_t i = 0; i < fast.trajectory.points.size(); ++i) {
    const TrajectoryPoint& a = fast.trajectory.points[i];
    const TrajectoryPoint& b = slow.trajectory.points[i];
    EXPECT_NEAR(b.time_from_start, k * a.time_from_start, 1e-12) << "point " << i;
    for (std::size_t j = 0; j < a.positions.size(); ++j) {
      EXPECT_DOUBLE_EQ(b.positions[j], a.positions[j]) << "point " << i << " joint " << j;
      if (!a.velocities.empty()) {
        EXPECT_NEAR(b.velocities[j], a.velocities[j] / k, 1e-12) << "point " << i << " joint " << j;
      }
    }
  }
  EXPECT_EQ(slow.trajectory.points.back().positions, goal);
}

TEST(PlanJointMove, AMoveToWhereTheArmIsHasNoPoints) {
  const ArmConfig config = rx200();
  const TimedMove m = plan_joint_move(config, config.home, config.home, 5);
  EXPECT_TRUE(m.trajectory.points.empty()) << m.trajectory.points.size() << " points";
}

TEST(SolvePose, TheBestSolutionPutsTheToolOnTheTarget) {
  const ArmConfig config = rx200();
  PoseTarget t;
  t.position = Eigen::Vector3d(0.05, 0.25, 0.06);
  t.pitch = kPi / 2;
  const IkResult r = solve_pose(config, t, config.home);
  ASSERT_FALSE(r.solutions.empty()) << r.note;
  const kin::ArmKinematics k(config);
  const Eigen::Vector3d at = k.fk_world(r.solutions.front().q).translation();
  EXPECT_LT((at - t.position).norm(), 1e-4) << "tool at (" << at.transpose() * 1e3 << ") mm for ("
                                            << t.position.transpose() * 1e3 << ") mm";
}

TEST(Hooks, TheStopFlagCancelsAtTheNextCheckAndProgressReachesTheCaller) {
  std::atomic<bool> stop{false};
  std::vector<std::string> heard;
  Hooks h;
  h.progress = [&](const std::string& s) { heard.push_back(s); };
  h.cancel = &stop;
  EXPECT_NO_THROW(h.check("repeat"));
  h.say("cycle 1 of 2");
  stop = true;
  try {
    h.check("repeat: cycle 1");
    FAIL() << "not cancelled";
  } catch (const Cancelled& e) {
    EXPECT_STREQ(e.what(), "repeat: cycle 1: stopped by the operator");
  }
  ASSERT_EQ(heard.size(), 1U);
  EXPECT_EQ(heard[0], "cycle 1 of 2");
  EXPECT_FALSE(Hooks{}.cancelled());
  EXPECT_NO_THROW(Hooks{}.say("nobody listens"));
}

TEST(MoveResult, RendersAsTextAndJson) {
  MoveResult r;
  r.what = "waypoint 2";
  r.succeeded = false;
  r.state = "ABORTED";
  r.reason = "path tolerance";
  r.duration = 1.25;
  r.lower_bound = 1.1;
  r.points = 40;
  r.goal = {0.1, 0.2, 0.3, 0.4, 0.5};
  EXPECT_EQ(to_text(r),
            "waypoint 2: ABORTED (path tolerance) in 1.25 s (the limits allow 1.1 s for the "
            "slowest joint alone)");
  const nlohmann::json j = to_json(r);
  EXPECT_EQ(j["move"], "waypoint 2");
  EXPECT_EQ(j["ok"], false);
  EXPECT_EQ(j["state"], "ABORTED");
  EXPECT_DOUBLE_EQ(j["duration_s"].get<double>(), 1.25);
  EXPECT_EQ(j["goal_rad"].get<std::vector<double>>(), r.goal);
  MoveResult there;
  there.what = "home";
  there.succeeded = true;
  there.state = "SUCCEEDED";
  EXPECT_EQ(to_text(there), "home: already there");
}

TEST(RepeatResult, CountsItsMovesForThePageAndListsTheirTrajectories) {
  RepeatResult r;
  r.cycles = 2;
  r.cycles_done = 2;
  r.succeeded = true;
  r.moves.resize(3);
  r.moves[1].what = "waypoint 1";
  r.gripper_events = 2;
  r.elapsed = 7.5;
  const nlohmann::json j = to_json(r);
  EXPECT_EQ(j["moves"], 3);
  EXPECT_EQ(j["trajectory"].size(), 3U);
  EXPECT_EQ(j["trajectory"][1]["move"], "waypoint 1");
  EXPECT_EQ(j["ok"], true);
  EXPECT_DOUBLE_EQ(j["elapsed_s"].get<double>(), 7.5);
}

TEST(Teach, StepsAsJsonAndTheNamesARecordingMayHave) {
  const std::vector<TeachStep> steps{{TeachStep::Kind::kWaypoint, {0.1, 0, 0, 0, 0}},
                                     {TeachStep::Kind::kClose, {}}};
  const nlohmann::json j = steps_json(steps);
  ASSERT_EQ(j.size(), 2U);
  EXPECT_EQ(j[0]["waypoint"][0], 0.1);
  EXPECT_EQ(j[1]["gripper"], "close");
  EXPECT_TRUE(plain_name("taught_2-b"));
  EXPECT_FALSE(plain_name(""));
  EXPECT_FALSE(plain_name("../etc"));
  EXPECT_FALSE(plain_name(std::string(65, 'a')));
  EXPECT_TRUE(plain_name(std::string(64, 'a')));
}

TEST(PickPlaceResult, StepsAsTheCommandLinePrintsThem) {
  PickPlaceStepResult move{"approach", "SUCCEEDED", false, 0.8, 0};
  PickPlaceStepResult close{"close", "done", true, 0, 0.0246};
  EXPECT_EQ(to_text(move), "approach SUCCEEDED in 0.8 s");
  EXPECT_EQ(to_text(close), "close done (pads 24.6 mm apart)");
  PickPlaceResult r;
  r.what = "pick";
  r.pitch = kPi / 2;
  r.steps = {move, close};
  const nlohmann::json j = to_json(r);
  EXPECT_EQ(j["pick"], "SUCCEEDED");
  EXPECT_NEAR(j["pitch_deg"].get<double>(), 90, 1e-9);
  EXPECT_DOUBLE_EQ(j["steps"][0]["duration_s"].get<double>(), 0.8);
  EXPECT_NEAR(j["steps"][1]["opening_mm"].get<double>(), 24.6, 1e-9);
}

TEST(Click, SucceedsWhenPickedAndPlacedWhereADropWasAsked) {
  task::ClickResult r;
  r.picked = true;
  r.block = "red large";
  ClickRequest grab_only{{10, 20}, std::nullopt};
  ClickRequest with_drop{{10, 20}, cv::Point2d(30, 40)};
  EXPECT_TRUE(succeeded(r, grab_only));
  EXPECT_FALSE(succeeded(r, with_drop));
  EXPECT_EQ(to_json(r, with_drop)["ok"], false);
  EXPECT_FALSE(to_json(r, with_drop).contains("to_mm"));
  r.placed = true;
  EXPECT_TRUE(succeeded(r, with_drop));
  EXPECT_TRUE(to_json(r, with_drop).contains("to_mm"));
}

TEST(Contest, PlanningChecksTheLevelAndSaysTheTowerOnlyForToTheSky) {
  const ArmConfig config = rx200();
  task::CellOptions o;
  ContestRequest req;
  req.contest = contest::Contest::kPickNSort;
  req.level = 1;
  const ContestPlanned p = plan_contest(config, o, req);
  EXPECT_DOUBLE_EQ(p.time_budget, contest::time_limit(req.contest));
  EXPECT_TRUE(tower_text(p).empty());
  req.level = 9;
  EXPECT_THROW((void)plan_contest(config, o, req), Error);
  req.level = 1;
  req.budget = 42;
  EXPECT_DOUBLE_EQ(plan_contest(config, o, req).time_budget, 42);
}

}  // namespace
}  // namespace armlab::host::ops
