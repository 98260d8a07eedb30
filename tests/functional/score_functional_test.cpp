// armlab-host score against armlab-hil's truth: a contest's board as armlab-hil starts it
// (--contest), the untouched board's score, and boards laid out as the rules want them
// (scene files) scoring full points through the real processes.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "hil.pb.h"
#include "support/hil_fixture.hpp"

namespace armlab::test {
namespace {

using namespace std::chrono_literals;
using json = nlohmann::json;

const char* const kRainbow[] = {"red", "orange", "yellow", "green", "blue", "violet"};

class ScoreTest : public ::testing::Test {
 protected:
  void start(std::vector<std::string> args) {
    hil_ = std::make_unique<HilProcess>(std::move(args));
    control_ = std::make_unique<host::HilClient>("127.0.0.1", hil_->control_port);
  }
  // armlab-host's exit status; its output (stdout and stderr) in output_.
  int host(std::vector<std::string> args) {
    args.insert(args.begin(), {"--config", std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml"});
    ChildProcess p(ARMLAB_HOST_EXE, args, true);
    const auto rc = p.wait_exit(30s);
    output_ = p.output();
    return rc ? *rc : -1;
  }
  json score(const std::string& contest, int level) {
    const int rc = host({"score", contest, "--level", std::to_string(level), "--hil",
                         "127.0.0.1:" + std::to_string(hil_->control_port), "--json"});
    EXPECT_EQ(rc, 0) << output_;
    try {
      return json::parse(output_);
    } catch (const json::exception&) {
      ADD_FAILURE() << "not JSON:\n" << output_;
      return json::object();
    }
  }

  std::unique_ptr<HilProcess> hil_;
  std::unique_ptr<host::HilClient> control_;
  std::string output_;
};

// A scene file's line for a cube with its bottom at z [m].
std::string cube(int id, const std::string& colour, double size, double x, double y, double z = 0,
                 const std::string& shape = "cube") {
  std::ostringstream o;
  o << "  - {id: " << id << ", shape: " << shape << ", colour: " << colour << ", size: " << size
    << ", x: " << x << ", y: " << y << ", z: " << z << "}\n";
  return o.str();
}

TEST_F(ScoreTest, PickNSortsStartingBoardScoresNothingAndASortedOneFullPoints) {
  // Given armlab-hil started on pick 'n sort level 2's board from seed 5
  start({"--contest", "pick-n-sort", "--level", "2", "--seed", "5"});
  const hil::v1::WorldState w = control_->world();
  ASSERT_TRUE(w.has_contest());
  EXPECT_EQ(w.contest().contest(), "pick-n-sort");
  EXPECT_EQ(w.contest().level(), 2U);
  EXPECT_EQ(w.contest().seed(), 5U);
  ASSERT_EQ(w.blocks_size(), 6);
  // When the untouched board is scored, then it earns nothing of its 200
  const json start_score = score("pick-n-sort", 2);
  EXPECT_EQ(start_score.value("total", -1), 0) << output_;
  EXPECT_EQ(start_score.value("full", -1), 200) << output_;
  ASSERT_EQ(host({"score", "pick-n-sort", "--level", "2", "--hil",
                  "127.0.0.1:" + std::to_string(hil_->control_port)}),
            0)
      << output_;
  EXPECT_NE(output_.find("total 0 of 200"), std::string::npos) << output_;
  EXPECT_NE(output_.find("blocks not sorted"), std::string::npos) << output_;
  // When the same blocks lie sorted (small left, large right, in the -y half)
  std::string yaml = "blocks:\n";
  double left = -0.12, right = 0.12;
  for (const auto& b : w.blocks()) {
    const bool small = b.size() < 0.03;
    yaml += cube(b.id(), b.colour(), b.size(), small ? left : right, -0.12);
    (small ? left : right) += small ? -0.04 : 0.05;
  }
  control_->load_scene_yaml(yaml);
  // Then it is full points with the on-time bonus
  const json sorted = score("pick-n-sort", 2);
  EXPECT_EQ(sorted.value("total", -1), 200) << output_;
  EXPECT_EQ(sorted.value("bonus", -1), 20) << output_;
  EXPECT_EQ(sorted.value("on_time", false), true) << output_;
}

TEST_F(ScoreTest, BoardsBuiltAsTheRulesWantScoreFullThroughTheTwin) {
  start({"--contest", "stack-em-high", "--level", "1", "--seed", "2"});
  // Pick 'n stack: two stacks of three large cubes on the tags at (-0.25, -0.025) and
  // (0.25, -0.025), dropped onto each other by the twin
  std::string stacks = "blocks:\n";
  for (int k = 0; k < 3; ++k) {
    stacks += cube(k + 1, kRainbow[k], 0.038, -0.25, -0.025, 0.038 * k);
    stacks += cube(k + 4, kRainbow[k + 3], 0.038, 0.25, -0.025, 0.038 * k);
  }
  control_->load_scene_yaml(stacks);
  json j = score("pick-n-stack", 1);
  EXPECT_EQ(j.value("total", -1), 260) << output_;
  EXPECT_EQ(j.value("full", -1), 260) << output_;
  // Stack 'em high: one rainbow stack of six large cubes, red at the bottom
  std::string tower = "blocks:\n";
  for (int k = 0; k < 6; ++k) tower += cube(k + 1, kRainbow[k], 0.038, 0.1, 0.2, 0.038 * k);
  control_->load_scene_yaml(tower);
  j = score("stack-em-high", 1);
  EXPECT_EQ(j.value("total", -1), 250) << output_;
  // Line 'em up level 2: a large and a small rainbow line
  std::string lines = "blocks:\n";
  for (int k = 0; k < 6; ++k) {
    lines += cube(k + 1, kRainbow[k], 0.038, -0.12 + 0.045 * k, 0.15);
    lines += cube(k + 7, kRainbow[k], 0.025, -0.10 + 0.032 * k, 0.25);
  }
  control_->load_scene_yaml(lines);
  j = score("line-em-up", 2);
  EXPECT_EQ(j.value("total", -1), 400) << output_;
  // To the sky: ten small cubes high
  std::string sky = "blocks:\n";
  for (int k = 0; k < 10; ++k) sky += cube(k + 1, kRainbow[k % 6], 0.025, 0.0, 0.2, 0.025 * k);
  control_->load_scene_yaml(sky);
  j = score("to-the-sky", 1);
  EXPECT_EQ(j.value("total", -1), 8 * 30 + 2 * 50) << output_;
}

TEST_F(ScoreTest, ABadContestOrLevelIsRefusedNamingIt) {
  start({"--contest", "to-the-sky", "--blocks", "12"});
  EXPECT_EQ(control_->world().blocks_size(), 12);
  const std::string hil = "127.0.0.1:" + std::to_string(hil_->control_port);
  EXPECT_EQ(host({"score", "pick-and-sort", "--hil", hil}), 1);
  EXPECT_NE(output_.find("unknown contest 'pick-and-sort'"), std::string::npos) << output_;
  EXPECT_EQ(host({"score", "to-the-sky", "--level", "2", "--hil", hil}), 1);
  EXPECT_NE(output_.find("contest to-the-sky has no level 2 (levels 1..1)"), std::string::npos)
      << output_;
  // armlab-hil refuses them at start too
  ChildProcess bad(ARMLAB_HIL_EXE, {"--contest", "line-em-up", "--level", "5"}, true);
  EXPECT_EQ(bad.wait_exit(10s).value_or(-1), 1) << bad.output();
  EXPECT_NE(bad.output().find("contest line-em-up has no level 5"), std::string::npos)
      << bad.output();
  ChildProcess seed(ARMLAB_HIL_EXE, {"--seed", "3"}, true);
  EXPECT_EQ(seed.wait_exit(10s).value_or(-1), 1) << seed.output();
  EXPECT_NE(seed.output().find("--seed 3: it seeds --contest's board"), std::string::npos)
      << seed.output();
}

}  // namespace
}  // namespace armlab::test
