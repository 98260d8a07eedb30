// The task layer end to end on the twin: armlab-host click (grab and drop by pixels) and
// armlab-host contest (look, plan, pick, place, verify), scored from the twin's ground truth.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "armlab/host/score/score.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "support/controller_fixture.hpp"

namespace armlab::test {
namespace {

using namespace std::chrono_literals;

const hil::v1::BlockState& block(const hil::v1::WorldState& w, int id) {
  for (const auto& b : w.blocks())
    if (b.id() == id) return b;
  throw std::runtime_error("no block " + std::to_string(id));
}

std::string describe(const hil::v1::WorldState& w) {
  std::ostringstream s;
  for (const auto& b : w.blocks())
    s << "  block " << b.id() << " " << b.colour() << " " << b.size() * 1e3 << " mm at ("
      << b.x() * 1e3 << ", " << b.y() * 1e3 << ", " << b.z() * 1e3 << ") level " << b.level()
      << (b.held() ? " held" : "") << "\n";
  return s.str();
}

// Most runs go in lockstep simulated time (armlab-hil --lockstep: minutes of motion in
// seconds, the same every time); the click tests and pick 'n sort level 1 run paced in real
// time, the default, so that both clocks stay covered.
class TaskTest : public ControllerTest {
 protected:
  void SetUp() override {}
  // The twin (paced in real time, or in lockstep) with a camera.
  void start_twin(std::vector<std::string> args) {
    if (lockstep_) {
      clock_ = scene_dir_.path() + "/clock";
      args.insert(args.end(), {"--lockstep", clock_});
      start(args, {"--lockstep", clock_});
    } else {
      args.insert(args.begin(), "--pace");
      start(args);
    }
  }
  // The twin with a camera on `scene` (a scene file's text).
  void start_with(const std::string& scene) {
    const std::string path = scene_dir_.path() + "/scene.yaml";
    std::ofstream(path) << scene;
    start_twin({"--camera", "127.0.0.1:0", "--fps", "10", "--scene", path});
    const auto c = hil_->process->wait_for_line("armlab-hil: camera ", 10s);
    ASSERT_TRUE(c) << hil_->process->output();
    camera_ = *c;
  }
  // The twin with a camera on the seeded board of a contest's level.
  void start_contest(const std::string& name, int level, int seed,
                     std::vector<std::string> more = {}) {
    std::vector<std::string> args{"--camera",  "127.0.0.1:0",
                                  "--fps",     "10",
                                  "--contest", name,
                                  "--level",   std::to_string(level),
                                  "--seed",    std::to_string(seed)};
    args.insert(args.end(), more.begin(), more.end());
    start_twin(args);
    const auto c = hil_->process->wait_for_line("armlab-hil: camera ", 10s);
    ASSERT_TRUE(c) << hil_->process->output();
    camera_ = *c;
  }
  // Runs the contest to its end and scores the twin's board from its truth.
  host::task::ScoreReport run_contest(contest::Contest c, int level,
                                      std::vector<std::string> more = {}) {
    std::vector<std::string> args{"contest",  std::string(contest::to_string(c)),
                                  "--level",  std::to_string(level),
                                  "--camera", camera_};
    args.insert(args.end(), more.begin(), more.end());
    const int rc = run_host(args, 400s);
    EXPECT_EQ(rc, 0) << output_;
    return host::task::score(c, level, hil_control_->world(), std::nullopt);
  }
  int run_host(std::vector<std::string> rest, std::chrono::milliseconds timeout) {
    std::vector<std::string> a = host_args();
    a.insert(a.end(), rest.begin(), rest.end());
    ChildProcess p(ARMLAB_HOST_EXE, a, true);
    const auto rc = p.wait_exit(timeout);
    output_ += p.output();
    return rc ? *rc : -1;
  }
  // Calibrates from the tags (the arm at its look pose first) and returns the calibration.
  host::vision::Calibration calibrate() {
    const std::string out = scene_dir_.path() + "/calibration.yaml";
    EXPECT_EQ(run_host({"calibrate", "--camera", camera_, "--out", out}, 30s), 0) << output_;
    calibration_ = out;
    return host::vision::load_calibration(out);
  }
  // armlab-host's options before the subcommand.
  std::vector<std::string> host_args() const {
    std::vector<std::string> a{"--config", std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml",
                               "--controller", "127.0.0.1:" + std::to_string(port_)};
    if (lockstep_) a.insert(a.end(), {"--lockstep", clock_});
    return a;
  }
  TempDir scene_dir_;
  std::string camera_, calibration_, output_;
  bool lockstep_ = true;
  std::string clock_;
};

TEST_F(TaskTest, TwoClicksMoveABlockToTheClickedPoint) {
  lockstep_ = false;
  start_with(
      "blocks:\n"
      "  - {id: 1, colour: red, size: 0.025, x: 0.12, y: 0.22, yaw: 0.3}\n"
      "  - {id: 2, colour: blue, size: 0.038, x: -0.15, y: 0.18, yaw: -0.2}\n");
  const host::vision::Calibration cal = calibrate();
  const auto before = hil_control_->world();
  const auto& red = block(before, 1);
  const auto grab = cal.world_to_pixel(Eigen::Vector3d(red.x(), red.y(), 0.025));
  const Eigen::Vector3d target(-0.05, 0.30, 0.0);
  const auto drop = cal.world_to_pixel(target);
  ASSERT_TRUE(grab && drop);
  ASSERT_EQ(
      run_host({"click", std::to_string(grab->x), std::to_string(grab->y), std::to_string(drop->x),
                std::to_string(drop->y), "--camera", camera_, "--calibration", calibration_},
               60s),
      0)
      << output_;
  const auto after = hil_control_->world();
  const auto& moved = block(after, 1);
  const double off = std::hypot(moved.x() - target.x(), moved.y() - target.y());
  EXPECT_LT(off, 0.005) << "the block landed " << off * 1e3 << " mm from the clicked point\n"
                        << describe(after) << output_;
  EXPECT_EQ(moved.level(), 0);
  // A second pair of clicks: the blue block, dropped on top of the red one.
  const auto& blue = block(after, 2);
  const auto grab2 = cal.world_to_pixel(Eigen::Vector3d(blue.x(), blue.y(), 0.038));
  const auto drop2 = cal.world_to_pixel(Eigen::Vector3d(moved.x(), moved.y(), 0.025));
  ASSERT_EQ(run_host({"click", std::to_string(grab2->x), std::to_string(grab2->y),
                      std::to_string(drop2->x), std::to_string(drop2->y), "--camera", camera_,
                      "--calibration", calibration_},
                     60s),
            0)
      << output_;
  const auto stacked = hil_control_->world();
  EXPECT_EQ(block(stacked, 2).level(), 1) << describe(stacked) << output_;
  EXPECT_EQ(block(stacked, 2).support(), 1) << describe(stacked);
}

TEST_F(TaskTest, AClickOnTheBareBoardIsRefusedNamingThePoint) {
  lockstep_ = false;
  start_with("blocks:\n  - {id: 1, colour: red, size: 0.025, x: 0.12, y: 0.22, yaw: 0.3}\n");
  const host::vision::Calibration cal = calibrate();
  const auto bare = cal.world_to_pixel(Eigen::Vector3d(-0.2, 0.3, 0.0));
  ASSERT_TRUE(bare);
  EXPECT_EQ(run_host({"click", std::to_string(bare->x), std::to_string(bare->y), "--camera",
                      camera_, "--calibration", calibration_},
                     30s),
            1)
      << output_;
  EXPECT_NE(output_.find("no block under pixel"), std::string::npos) << output_;
  EXPECT_EQ(hil_control_->world().events().grasps(), 0U);
}

TEST_F(TaskTest, PickNSortLevelOneSortsTheLargeBlocksToTheRightOfTheArm) {
  lockstep_ = false;
  start_with(
      "blocks:\n"
      "  - {id: 1, colour: red, size: 0.038, x: -0.14, y: 0.21, yaw: 0.4}\n"
      "  - {id: 2, colour: green, size: 0.038, x: 0.02, y: 0.27, yaw: -0.5}\n"
      "  - {id: 3, colour: blue, size: 0.038, x: 0.17, y: 0.17, yaw: 0.1}\n");
  ASSERT_EQ(run_host({"contest", "pick-n-sort", "--level", "1", "--camera", camera_}, 120s), 0)
      << output_;
  const auto w = hil_control_->world();
  for (const auto& b : w.blocks()) {
    EXPECT_LT(b.y() + b.size() / 2, 0.0) << describe(w) << output_;
    EXPECT_GT(b.x() - b.size() / 2, 0.0) << describe(w) << output_;
    EXPECT_FALSE(b.held());
  }
  EXPECT_EQ(w.events().misses(), 0U) << output_;
  EXPECT_EQ(w.events().knocks(), 0U) << output_;
}

TEST_F(TaskTest, StackEmHighLevelOneBuildsTheRainbowRedAtTheBottom) {
  start_with(
      "blocks:\n"
      "  - {id: 1, colour: violet, size: 0.038, x: -0.15, y: 0.20, yaw: 0.3}\n"
      "  - {id: 2, colour: orange, size: 0.038, x: 0.00, y: 0.25, yaw: 0.5}\n"
      "  - {id: 3, colour: yellow, size: 0.038, x: 0.18, y: 0.22, yaw: -0.3}\n"
      "  - {id: 4, colour: green, size: 0.038, x: -0.05, y: 0.15, yaw: 0.1}\n"
      "  - {id: 5, colour: blue, size: 0.038, x: 0.08, y: 0.30, yaw: -0.6}\n"
      "  - {id: 6, colour: red, size: 0.038, x: -0.22, y: 0.12, yaw: 0.7}\n");
  ASSERT_EQ(run_host({"contest", "stack-em-high", "--level", "1", "--camera", camera_}, 200s), 0)
      << output_;
  const auto w = hil_control_->world();
  // Red (block 6) at the bottom, then orange, yellow, green, blue, violet.
  const int order[] = {6, 2, 3, 4, 5, 1};
  for (int level = 0; level < 6; ++level)
    EXPECT_EQ(block(w, order[level]).level(), level) << describe(w) << output_;
}

// Level 3 on its seeded board: the small cubes' rainbow and the semicircles' and arches' own,
// each upright, every point of the level's 600 from the twin's truth.
TEST_F(TaskTest, StackEmHighLevelThreeStacksTheSemicirclesAndArchesApart) {
  start_contest("stack-em-high", 3, 4);
  const auto r = run_contest(contest::Contest::kStackEmHigh, 3);
  EXPECT_EQ(r.points, 600) << host::task::to_text(r) << describe(hil_control_->world()) << output_;
}

// One level of each remaining contest on its seeded board, scored from the twin's truth.
TEST_F(TaskTest, LineEmUpLevelOneReachesFullScore) {
  start_contest("line-em-up", 1, 5);
  const auto r = run_contest(contest::Contest::kLineEmUp, 1);
  EXPECT_EQ(r.points, r.full - r.bonus_available)
      << host::task::to_text(r) << describe(hil_control_->world()) << output_;
}

// To the sky's tower on the twin: four of six cubes, each counted from the tower's height.
TEST_F(TaskTest, ToTheSkyStacksTheBlocksItIsAskedFor) {
  start_contest("to-the-sky", 1, 2, {"--blocks", "6"});
  const auto r = run_contest(contest::Contest::kToTheSky, 1, {"--blocks", "4"});
  int tallest = 0;
  const auto w = hil_control_->world();
  for (const auto& b : w.blocks()) tallest = std::max(tallest, b.level() + 1);
  EXPECT_EQ(tallest, 4) << host::task::to_text(r) << describe(w) << output_;
  EXPECT_EQ(r.points, 4 * 30) << host::task::to_text(r);
  EXPECT_EQ(w.events().knocks(), 0U) << output_;
}

// Grips that fail on a crowded block: on this board the orange large cube, next for the large
// stack, has neighbours in the way of both pairs of pads, and a grasp there misses (the pad
// comes down on a neighbour and pushes both). Missed once, the neighbour in the way is moved
// aside and the cube is taken; the level ends at full score.
TEST_F(TaskTest, AGraspMissedOnACrowdedBlockMovesTheNeighbourAsideAndTakesIt) {
  start_contest("stack-em-high", 2, 3);
  const auto r = run_contest(contest::Contest::kStackEmHigh, 2);
  EXPECT_NE(output_.find("out of the way of the orange large"), std::string::npos) << output_;
  EXPECT_EQ(r.points, 500) << host::task::to_text(r) << describe(hil_control_->world()) << output_;
}

// The whole tower on a seeded board: the bound the reach analysis states (19 cubes of 25 mm),
// its high places tilted toward the side with the pads level, approached and left level
// toward the base, so that no place knocks the tower (every knock and topple the twin saw
// is printed on failure).
TEST_F(TaskTest, ToTheSkyBuildsTheTowerToTheArmsBoundWithoutToppling) {
  start_contest("to-the-sky", 1, 5);
  const auto r = run_contest(contest::Contest::kToTheSky, 1);
  int tallest = 0;
  const auto w = hil_control_->world();
  for (const auto& b : w.blocks()) tallest = std::max(tallest, b.level() + 1);
  EXPECT_EQ(tallest, 19) << host::task::to_text(r) << describe(w) << output_;
  EXPECT_EQ(r.points, 8 * 30 + 11 * 50) << host::task::to_text(r);
  EXPECT_EQ(w.events().topples(), 0U) << w.events().knocks() << " knocks\n" << output_;
  EXPECT_NE(output_.find("the arm can build 19 cubes of 25 mm"), std::string::npos) << output_;
}

// The course team's failure modes (../shared/CONTESTS.md): grips that fail, stacks that
// fall, runs over time. Each test makes the cause happen in the twin and checks the recovery.

// Grip offsets: a calibration that no longer matches the camera (bumped, or from another
// day) puts every grip off the blocks. The cause: detections 10 mm and more from the truth.
// The recovery: the tags, seen away from where the calibration expects them, calibrate the
// camera again before the first pick; every block is then sorted with no miss and no knock.
TEST_F(TaskTest, AnOffCalibrationIsFoundByTheTagsAndRedoneSoNoGripMisses) {
  start_with(
      "blocks:\n"
      "  - {id: 1, colour: red, size: 0.025, x: -0.12, y: 0.22, yaw: 0.4}\n"
      "  - {id: 2, colour: blue, size: 0.025, x: 0.10, y: 0.26, yaw: -0.3}\n");
  host::vision::Calibration cal = calibrate();
  cal.world_from_camera.pretranslate(Eigen::Vector3d(0.012, -0.009, 0.0));
  const std::string off = scene_dir_.path() + "/off.yaml";
  host::vision::save_calibration(off, cal);
  // The cause: detected through the off calibration, the blocks are that far off.
  ASSERT_EQ(run_host({"--json", "detect", "--camera", camera_, "--calibration", off}, 30s), 0)
      << output_;
  const auto first = output_.find("\"blocks\"");
  ASSERT_NE(first, std::string::npos) << output_;
  const auto x_at = output_.find("\"x\":", first);
  const auto y_at = output_.find("\"y\":", first);
  ASSERT_TRUE(x_at != std::string::npos && y_at != std::string::npos) << output_;
  const Eigen::Vector2d seen(std::stod(output_.substr(x_at + 4)),
                             std::stod(output_.substr(y_at + 4)));
  double nearest = 1;
  const auto truth = hil_control_->world();
  for (const auto& b : truth.blocks())
    nearest = std::min(nearest, std::hypot(seen.x() - b.x(), seen.y() - b.y()));
  EXPECT_GT(nearest, 0.010) << "the off calibration should put a block 10 mm or more away; "
                            << nearest * 1e3 << " mm";
  output_.clear();
  ASSERT_EQ(run_host({"contest", "pick-n-sort", "--level", "1", "--camera", camera_,
                      "--calibration", off},
                     180s),
            0)
      << output_;
  EXPECT_NE(output_.find("recalibrated"), std::string::npos) << output_;
  const auto w = hil_control_->world();
  for (const auto& b : w.blocks()) {
    EXPECT_LT(b.y() + b.size() / 2, 0.0) << describe(w) << output_;
    EXPECT_LT(b.x() + b.size() / 2, 0.0) << "small blocks go left\n" << describe(w);
  }
  EXPECT_EQ(w.events().misses(), 0U) << output_;
  EXPECT_EQ(w.events().knocks(), 0U) << output_;
}

// Stacking collisions: a stack knocked down while the contest runs (its top block thrown
// onto the board between two moves). The recovery: the next look finds the stack short, and
// the plan builds it again; pick 'n stack level 1 still reaches full score (this is also that
// level's end-to-end test).
TEST_F(TaskTest, PickNStackLevelOneReachesFullScoreWithAStackKnockedDownMidRun) {
  start_contest("pick-n-stack", 1, 3);
  std::vector<std::string> args = host_args();
  args.insert(args.end(),
              {"--json", "contest", "pick-n-stack", "--level", "1", "--camera", camera_});
  ChildProcess run(ARMLAB_HOST_EXE, args, true);
  // After the second landing a stack has two blocks: knock its top one down.
  bool knocked = false;
  for (int landed = 0; landed < 2;) {
    if (!run.wait_for_line("{\"event\":\"landed\"", 200s)) break;
    ++landed;
  }
  auto w = hil_control_->world();
  std::ostringstream scene;
  scene << "blocks:\n";
  for (const auto& b : w.blocks()) {
    double x = b.x(), y = b.y(), z = b.z() - b.size() / 2;
    if (b.level() >= 1 && !knocked) {
      x = 0.22;  // off the stack, onto the board's free right edge
      y = 0.35;
      z = 0;
      knocked = true;
    }
    scene << "  - {id: " << b.id() << ", shape: " << b.shape() << ", colour: " << b.colour()
          << ", size: " << b.size() << ", x: " << x << ", y: " << y << ", z: " << z
          << ", yaw: " << b.yaw() << "}\n";
  }
  ASSERT_TRUE(knocked) << "no stacked block after two landings\n" << describe(w) << run.output();
  hil_control_->load_scene_yaml(scene.str());
  const auto rc = run.wait_exit(400s);
  output_ = run.output();
  ASSERT_TRUE(rc && *rc == 0) << output_;
  const auto r =
      host::task::score(contest::Contest::kPickNStack, 1, hil_control_->world(), std::nullopt);
  EXPECT_EQ(r.points, r.full - r.bonus_available)
      << host::task::to_text(r) << describe(hil_control_->world()) << output_;
}

// Over time: a budget too short for the task. The run does not begin a move it cannot finish
// (one takes about as long as the ones before), ends inside the budget holding nothing, says
// why (exit status 3: the goal not met), and the score counts what was done.
TEST_F(TaskTest, ARunOverItsBudgetStopsOnTimeAndHoldsNothing) {
  start_with(
      "blocks:\n"
      "  - {id: 1, colour: red, size: 0.038, x: -0.14, y: 0.21, yaw: 0.4}\n"
      "  - {id: 2, colour: green, size: 0.038, x: 0.02, y: 0.27, yaw: -0.5}\n"
      "  - {id: 3, colour: blue, size: 0.038, x: 0.17, y: 0.17, yaw: 0.1}\n");
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(
      run_host({"contest", "pick-n-sort", "--level", "1", "--camera", camera_, "--budget", "25"},
               120s),
      3)
      << output_;
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_NE(output_.find("out of time"), std::string::npos) << output_;
  const auto end = output_.find("goal not met in ");
  ASSERT_NE(end, std::string::npos) << output_;
  const double run_s = std::stod(output_.substr(end + 16));
  EXPECT_LE(run_s, 25.0) << "the run ended over its budget\n" << output_;
  EXPECT_LT(took, 25 + 15) << "the budget and the start (calibration) " << output_;
  const auto w = hil_control_->world();
  int sorted = 0;
  for (const auto& b : w.blocks()) {
    EXPECT_FALSE(b.held()) << describe(w);
    if (b.y() + b.size() / 2 < 0 && b.x() - b.size() / 2 > 0) ++sorted;
  }
  EXPECT_GE(sorted, 1) << "what was done in time counts\n" << describe(w) << output_;
  EXPECT_LT(sorted, 3) << "25 s is too short for three blocks\n" << describe(w) << output_;
}

}  // namespace
}  // namespace armlab::test
