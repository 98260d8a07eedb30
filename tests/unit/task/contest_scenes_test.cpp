// The contests' starting boards (hil/contest_scenes.hpp), the twin's control interface
// loading them, and the truth it tracks for scoring (hil/scene_tracker.hpp).
#include "armlab/hil/contest_scenes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <set>

#include "armlab/common/contest_geometry.hpp"
#include "armlab/common/error.hpp"
#include "armlab/hil/control_server.hpp"
#include "armlab/hil/scene_tracker.hpp"
#include "armlab/hil/world.hpp"
#include "armlab/host/motion/ik.hpp"
#include "armlab/host/motion/pick_place.hpp"
#include "hil.pb.h"

namespace armlab::hil {
namespace {

using contest::Contest;
constexpr std::uint64_t kSeeds = 20;

const ArmConfig& config() {
  static const ArmConfig c = load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  return c;
}
const Board& board() {
  static const Board b = load_board(std::string(ARMLAB_SOURCE_DIR) + "/config/board.yaml");
  return b;
}

// "cube red 38" for a block; the multiset of a scene's kinds.
std::string kind(const Block& b) {
  return std::string(to_string(b.shape)) + " " + std::string(to_string(b.colour)) + " " +
         std::to_string(static_cast<int>(std::lround(b.size * 1e3)));
}
std::multiset<std::string> kinds(const std::vector<Block>& blocks) {
  std::multiset<std::string> out;
  for (const Block& b : blocks) out.insert(kind(b));
  return out;
}
std::multiset<std::string> rainbow(int size_mm, const std::string& shape = "cube") {
  std::multiset<std::string> out;
  for (Colour c : kColours)
    out.insert(shape + " " + std::string(to_string(c)) + " " + std::to_string(size_mm));
  return out;
}
std::multiset<std::string> operator+(std::multiset<std::string> a,
                                     const std::multiset<std::string>& b) {
  a.insert(b.begin(), b.end());
  return a;
}

int count_if(const std::vector<Block>& blocks, auto pred) {
  return static_cast<int>(std::count_if(blocks.begin(), blocks.end(), pred));
}
bool is_small(const Block& b) {
  return b.shape == Shape::kCube && std::abs(b.size - kSmallBlock) < 1e-9;
}
bool is_large(const Block& b) {
  return b.shape == Shape::kCube && std::abs(b.size - kLargeBlock) < 1e-9;
}

// The rules' contents of one board (CONTESTS.md and the brief of docs/contests.md).
void expect_contents(Contest c, int level, const std::vector<Block>& s, std::uint64_t seed) {
  const std::string at = std::string(contest::to_string(c)) + " L" + std::to_string(level) +
                         " seed " + std::to_string(seed);
  const auto cubes = [&] {
    return count_if(s, [](const Block& b) { return b.shape == Shape::kCube; });
  };
  switch (c) {
    case Contest::kPickNSort:
      if (level == 1) {
        EXPECT_EQ(kinds(s),
                  (std::multiset<std::string>{"cube red 38", "cube green 38", "cube blue 38"}))
            << at;
      }
      if (level == 2) {
        EXPECT_EQ(count_if(s, is_small), 3) << at;
        EXPECT_EQ(count_if(s, is_large), 3) << at;
        std::set<Colour> colours;
        for (const Block& b : s) colours.insert(b.colour);
        EXPECT_EQ(colours.size(), 6U) << at;
      }
      if (level == 3) {
        EXPECT_EQ(s.size(), 9U) << at;
        EXPECT_EQ(count_if(s, is_small) + count_if(s, is_large), 9) << at;
      }
      break;
    case Contest::kPickNStack:
      if (level == 1) {
        EXPECT_EQ(kinds(s), rainbow(38)) << at;
      }
      if (level == 2) {
        EXPECT_EQ(count_if(s, is_small), 3) << at;
        EXPECT_EQ(count_if(s, is_large), 3) << at;
      }
      if (level == 3) {
        EXPECT_EQ(count_if(s, is_small) + count_if(s, is_large), 6) << at;
      }
      EXPECT_EQ(s.size(), 6U) << at;
      break;
    case Contest::kLineEmUp: {
      const auto cube_kinds = [&] {
        std::vector<Block> only;
        for (const Block& b : s)
          if (b.shape == Shape::kCube) only.push_back(b);
        return kinds(only);
      };
      EXPECT_EQ(cube_kinds(), level == 1 ? rainbow(38) : rainbow(38) + rainbow(25)) << at;
      std::set<Shape> shapes;
      for (const Block& b : s)
        if (b.shape != Shape::kCube) shapes.insert(b.shape);
      EXPECT_EQ(static_cast<int>(s.size()) - cubes(), level == 3 ? 4 : 0) << at;
      if (level == 3) {
        EXPECT_EQ(shapes.size(), 3U) << at << ": cylinders, semicircles and arches";
      }
      break;
    }
    case Contest::kStackEmHigh: {
      if (level == 1) {
        EXPECT_EQ(kinds(s), rainbow(38)) << at;
      }
      if (level == 2) {
        EXPECT_EQ(kinds(s), rainbow(38) + rainbow(25)) << at;
      }
      if (level == 3) {
        EXPECT_EQ(count_if(s, is_small), 6) << at;
        std::set<Colour> colours;
        for (const Block& b : s) {
          if (b.shape == Shape::kCube) continue;
          EXPECT_TRUE(b.shape == Shape::kSemicircle || b.shape == Shape::kArch) << at;
          colours.insert(b.colour);
        }
        EXPECT_EQ(colours.size(), 6U) << at;
        EXPECT_EQ(s.size(), 12U) << at;
      }
      break;
    }
    case Contest::kToTheSky:
      EXPECT_EQ(count_if(s, is_small), kSkyDefaultBlocks) << at;
      EXPECT_EQ(static_cast<int>(s.size()), kSkyDefaultBlocks) << at;
      break;
  }
}

// The highest pre-stack a level allows (1 = none).
int allowed_stack(Contest c, int level) {
  if (c == Contest::kLineEmUp && level >= 2) return 4;
  if ((c == Contest::kPickNSort || c == Contest::kPickNStack) && level == 3) return 2;
  return 1;
}

void expect_placement(Contest c, int level, const std::vector<Block>& s, std::uint64_t seed,
                      int& highest) {
  const std::string at = std::string(contest::to_string(c)) + " L" + std::to_string(level) +
                         " seed " + std::to_string(seed);
  const contest::ToolBox box = contest::tool_box(board());
  for (const Block& b : s) {
    const Eigen::Vector3d p = b.pose.translation();
    EXPECT_TRUE(contest::kStartRegion.contains(p.x(), p.y()))
        << at << ": block " << b.id << " at (" << p.x() << ", " << p.y() << ") r "
        << std::hypot(p.x(), p.y());
    if (c == Contest::kPickNStack) {
      EXPECT_TRUE(p.x() >= box.x_min + kToolBoxMargin && p.x() <= box.x_max - kToolBoxMargin &&
                  p.y() <= box.y_max - kToolBoxMargin)
          << at << ": block " << b.id << " at (" << p.x() << ", " << p.y() << ") near the box edge";
    }
  }
  // No overlaps: the world takes the scene as it is (it refuses overlaps), nothing falls.
  World w(config(), board());
  ASSERT_NO_THROW(w.load(s)) << at;
  EXPECT_EQ(w.events().topples, 0U) << at;
  for (std::size_t i = 0; i < s.size(); ++i) {
    for (std::size_t k = i + 1; k < s.size(); ++k) {
      const double dz = std::abs(s[i].pose.translation().z() - s[k].pose.translation().z());
      if (dz < (s[i].height() + s[k].height()) / 2 - 1e-6) {
        EXPECT_FALSE(footprints_overlap(s[i], s[k], 2e-4))
            << at << ": " << s[i].id << ", " << s[k].id;
      }
    }
  }
  for (const BlockTruth& t : w.truth()) {
    EXPECT_GE(t.level, 0) << at;
    EXPECT_LT(t.level, allowed_stack(c, level)) << at << ": block " << t.block.id;
    highest = std::max(highest, t.level + 1);
    // Stacks are cubes on cubes of the same size or larger.
    if (t.support >= 0) {
      const auto base =
          std::find_if(s.begin(), s.end(), [&](const Block& b) { return b.id == t.support; });
      ASSERT_NE(base, s.end());
      EXPECT_EQ(t.block.shape, Shape::kCube) << at;
      EXPECT_EQ(base->shape, Shape::kCube) << at;
      EXPECT_GE(base->size, t.block.size - 1e-9) << at;
    }
  }
}

TEST(ContestScenes, EveryContestAndLevelHoldsWhatTheRulesSayWhereTheArmCanPickIt) {
  for (Contest c : contest::kContests) {
    for (int level = 1; level <= contest::level_count(c); ++level) {
      int highest = 0;
      std::set<long> yaws;
      for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
        // Given a contest's board from a seed
        const std::vector<Block> s = contest_scene(board(), c, level, seed);
        // Then it holds what the rules say, where the arm can reach, and repeats per seed
        expect_contents(c, level, s, seed);
        expect_placement(c, level, s, seed, highest);
        EXPECT_EQ(scene_to_yaml(s), scene_to_yaml(contest_scene(board(), c, level, seed)));
        for (const Block& b : s) yaws.insert(std::lround(yaw_of(b.pose.linear()) * 100));
        if (c == Contest::kLineEmUp && level >= 2) {
          int stacked = 0;
          for (const Block& b : s) stacked += b.pose.translation().z() > b.height() / 2 + 1e-4;
          EXPECT_GT(stacked, 0) << "line-em-up L" << level << " seed " << seed
                                << " starts unstacked";
        }
      }
      const std::string at = std::string(contest::to_string(c)) + " L" + std::to_string(level);
      EXPECT_NE(scene_to_yaml(contest_scene(board(), c, level, 1)),
                scene_to_yaml(contest_scene(board(), c, level, 2)))
          << at;
      EXPECT_GT(yaws.size(), 20U) << at << ": yaws not random";
      // The stacked levels do stack over 20 seeds, up to their limit for line 'em up
      if (allowed_stack(c, level) > 1) {
        EXPECT_GE(highest, 2) << at;
      }
      if (c == Contest::kLineEmUp && level >= 2) {
        EXPECT_GE(highest, 3) << at;
      }
    }
  }
}

TEST(ContestScenes, ToTheSkyTakesACountAndTheRegionHoldsFarMore) {
  // Given to the sky with a count
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const auto s = contest_scene(board(), Contest::kToTheSky, 1, seed, kMaxSkyBlocks);
    ASSERT_EQ(static_cast<int>(s.size()), kMaxSkyBlocks) << "seed " << seed;
    int highest = 0;
    expect_placement(Contest::kToTheSky, 1, s, seed, highest);
  }
  EXPECT_EQ(contest_scene(board(), Contest::kToTheSky, 1, 3, 7).size(), 7U);
  // And the limit is under half what the region holds: 48 small cubes fit for every seed
  SceneSpec spec = contest_spec(board(), Contest::kToTheSky, 1, 1, 1);
  spec.objects.assign(48, SceneObject{Shape::kCube, Colour::kRed, kSmallBlock});
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed)
    EXPECT_EQ(generate_scene(board(), spec, seed).size(), 48U) << "seed " << seed;
}

std::string refusal(Contest c, int level, int blocks) {
  try {
    (void)contest_scene(board(), c, level, 1, blocks);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ContestScenes, ALevelOrCountOutsideTheRulesIsRefusedNamingIt) {
  EXPECT_NE(
      refusal(Contest::kPickNSort, 4, 0).find("contest pick-n-sort has no level 4 (levels 1..3)"),
      std::string::npos)
      << refusal(Contest::kPickNSort, 4, 0);
  EXPECT_NE(refusal(Contest::kToTheSky, 2, 0).find("has no level 2 (levels 1..1)"),
            std::string::npos)
      << refusal(Contest::kToTheSky, 2, 0);
  EXPECT_NE(refusal(Contest::kPickNSort, 1, 5).find("a count of 5 blocks was given"),
            std::string::npos)
      << refusal(Contest::kPickNSort, 1, 5);
  EXPECT_NE(refusal(Contest::kToTheSky, 1, 41).find("41 blocks is outside 1..40"),
            std::string::npos)
      << refusal(Contest::kToTheSky, 1, 41);
}

// ---------------------------------------------------------------------------------------
// The control interface and the tracker

class ContestControl : public ::testing::Test {
 protected:
  ContestControl() : bus_(config(), BusOptions{}), world_(config(), board()), tracker_(world_) {
    bus_.attach(&tracker_);
    twin_.world = &world_;
    twin_.tracker = &tracker_;
  }
  ~ContestControl() override { bus_.attach(nullptr); }

  v1::HilResponse call(const v1::HilRequest& r) {
    bool malformed = false;
    v1::HilResponse resp;
    EXPECT_TRUE(resp.ParseFromString(
        ControlServer::handle(bus_, mutex_, r.SerializeAsString(), malformed, twin_)));
    return resp;
  }
  v1::HilResponse load(const std::string& name, std::uint32_t level, std::uint64_t seed,
                       std::uint32_t blocks = 0) {
    v1::HilRequest r;
    v1::ContestScene* c = r.mutable_load_scene()->mutable_contest();
    c->set_contest(name);
    c->set_level(level);
    c->set_seed(seed);
    c->set_blocks(blocks);
    return call(r);
  }
  v1::WorldState world() {
    v1::HilRequest r;
    r.mutable_get_world();
    return call(r).world();
  }

  ServoBus bus_;
  World world_;
  SceneTracker tracker_;
  std::mutex mutex_;
  TwinAccess twin_;
};

TEST_F(ContestControl, AContestSceneLoadsWithItsOriginAndTimesAndBadOnesAreRefused) {
  // Given an emulator that has run for a second
  bus_.advance(1.0);
  // When a contest's board is asked for
  const v1::HilResponse ok = load("line-em-up", 2, 9);
  ASSERT_TRUE(ok.ok()) << ok.error();
  // Then it is the generator's board, and the truth says what it was made for and when
  EXPECT_EQ(ok.world().blocks_size(), 12);
  EXPECT_EQ(ok.world().blocks_size(),
            static_cast<int>(contest_scene(board(), Contest::kLineEmUp, 2, 9).size()));
  EXPECT_EQ(ok.world().contest().contest(), "line-em-up");
  EXPECT_EQ(ok.world().contest().level(), 2U);
  EXPECT_EQ(ok.world().contest().seed(), 9U);
  EXPECT_EQ(ok.world().contest().blocks(), 12U);
  EXPECT_NEAR(ok.world().scene_time(), bus_.time(), 1e-12);
  EXPECT_NEAR(ok.world().last_change_time(), bus_.time(), 1e-12);
  EXPECT_GT(bus_.time(), 0.99);
  EXPECT_EQ(ok.world().tool_min_size(), 0) << "no step since the load";
  // And an unknown contest, a level out of range or a count it does not take is refused,
  // naming the value and the rule, and the board stays
  const v1::HilResponse bad = load("pick-and-sort", 1, 1);
  EXPECT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("unknown contest 'pick-and-sort' (known: pick-n-sort, pick-n-stack"),
            std::string::npos)
      << bad.error();
  const v1::HilResponse level = load("stack-em-high", 7, 1);
  EXPECT_NE(level.error().find("contest stack-em-high has no level 7 (levels 1..3)"),
            std::string::npos)
      << level.error();
  const v1::HilResponse huge = load("to-the-sky", 1, 1, 4000000000U);
  EXPECT_NE(huge.error().find("contest.blocks 4000000000 is above the limit of 40"),
            std::string::npos)
      << huge.error();
  EXPECT_NE(load("pick-n-sort", 1, 1, 3).error().find("only to-the-sky takes a count"),
            std::string::npos);
  EXPECT_EQ(world().blocks_size(), 12);
  EXPECT_EQ(world().contest().contest(), "line-em-up");
  // And a scene file clears the contest
  v1::HilRequest yaml;
  yaml.mutable_load_scene()->set_yaml(
      "blocks:\n  - {id: 1, colour: red, size: 0.025, x: 0.1, y: 0.2}\n");
  ASSERT_TRUE(call(yaml).ok());
  EXPECT_FALSE(world().has_contest());
  EXPECT_EQ(load("to-the-sky", 1, 4, 10).world().blocks_size(), 10);
}

// Found by the hil_control fuzz target: yaml-cpp names the byte it stopped at, and a byte of a
// multi-byte character alone is not UTF-8, so the refusal's text made a response that no
// client could parse.
TEST_F(ContestControl, AScenesYamlErrorQuotingHalfACharacterStillMakesAResponseThatParses) {
  // Given a scene whose double-quoted scalar escapes U+10FFFF (F4 8F BF BF), which YAML has
  // no escape for
  v1::HilRequest r;
  r.set_sequence(7);
  r.mutable_load_scene()->set_yaml("blocks: \"\\\xF4\x8F\xBF\xBF\"\n");
  bool malformed = false;
  const std::string bytes =
      ControlServer::handle(bus_, mutex_, r.SerializeAsString(), malformed, twin_);
  // Then the refusal parses, says what was wrong and shows the byte
  v1::HilResponse resp;
  ASSERT_TRUE(resp.ParseFromString(bytes)) << bytes.size() << " bytes";
  EXPECT_FALSE(malformed);
  EXPECT_FALSE(resp.ok());
  EXPECT_EQ(resp.sequence(), 7U);
  EXPECT_NE(resp.error().find("unknown escape character: \\xF4"), std::string::npos)
      << resp.error();
}

TEST_F(ContestControl, TheToolsExtremesSinceTheLoadAreInTheTruth) {
  // Given a board loaded at 0.5 s with the arm at rest (sleep pose)
  bus_.advance(0.5);
  const double loaded_at = bus_.time();
  ASSERT_TRUE(load("pick-n-stack", 1, 3).ok());
  bus_.advance(0.6);
  const v1::WorldState rest = world();
  ASSERT_EQ(rest.tool_min_size(), 3);
  ASSERT_EQ(rest.tool_max_size(), 3);
  const Eigen::Vector3d at_rest = world_.tool().translation();
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(rest.tool_min(i), at_rest[i], 1e-9);
    EXPECT_NEAR(rest.tool_max(i), at_rest[i], 1e-9);
  }
  // At rest the tool point is inside pick 'n stack's box
  EXPECT_TRUE(contest::tool_box(board()).contains(at_rest))
      << at_rest.transpose() << " outside the tool box";
  // When the waist is turned by hand a quarter turn (torque is off)
  bus_.back_drive("waist", kPi / 2, 0);
  bus_.advance(0.8);
  // Then the extremes span both poses and no board change is counted
  const v1::WorldState turned = world();
  const Eigen::Vector3d now = world_.tool().translation();
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(turned.tool_min(i), std::min(at_rest[i], now[i]), 1e-6) << "axis " << i;
    EXPECT_NEAR(turned.tool_max(i), std::max(at_rest[i], now[i]), 1e-6) << "axis " << i;
  }
  EXPECT_GT(std::abs(now.x() - at_rest.x()), 0.05) << now.transpose();
  EXPECT_NEAR(turned.last_change_time(), loaded_at, 1e-12);
  EXPECT_NEAR(turned.scene_time(), loaded_at, 1e-12);
  // And a new load starts them anew
  ASSERT_TRUE(load("pick-n-stack", 1, 3).ok());
  EXPECT_EQ(world().tool_min_size(), 0);
}

// The tool pointing down at `p` with the fingers at `yaw` (IK), stepped in 1 mm steps with
// the gripper joint at `gripper`; the tracker sees each step at 1 ms intervals.
struct Driver {
  World& world;
  SceneTracker& tracker;
  host::InverseKinematics ik{config()};
  kin::JointAngles q{};
  double time = 0;

  void step(double gripper) {
    world.step(q, gripper);
    tracker.observe(time += 1e-3);
  }
  void start(const Eigen::Vector3d& at, double gripper) {
    host::IkTarget t = host::world_to_base_target(world.kinematics(), at, kPi / 2, 0);
    t.fold_cube_symmetry = true;
    q = ik.solve(t, kin::JointAngles{}).solutions.front().q;
    step(gripper);
  }
  void move(const Eigen::Vector3d& to, double gripper) {
    const Eigen::Vector3d from = world.tool().translation();
    const int n = std::max(1, static_cast<int>((to - from).norm() / 1e-3));
    for (int k = 1; k <= n; ++k) {
      host::IkTarget t = host::world_to_base_target(
          world.kinematics(), from + (to - from) * (double(k) / n), kPi / 2, 0);
      t.fold_cube_symmetry = true;
      q = ik.solve(t, q).solutions.front().q;
      step(gripper);
    }
  }
};

TEST(SceneTracker, AGraspIsAChangeAndTheToolsPathWidensTheExtremes) {
  // Given one block and the tool above it, open, the scene loaded at 0
  World w(config(), board());
  SceneTracker tracker(w);
  Block b;
  b.id = 1;
  b.size = kLargeBlock;
  b.pose = upright_pose(0, 0.2, kLargeBlock / 2, 0);
  w.load({b});
  tracker.loaded(0);
  const auto gripper = static_cast<std::size_t>(config().joint_index(config().gripper.joint));
  const double open = config().joints[gripper].upper;
  Driver d{w, tracker};
  d.start({0, 0.2, 0.15}, open);
  EXPECT_NEAR(tracker.last_change_time(), 0, 1e-12);
  // When it goes down and closes on the block
  d.move({0, 0.2, 0.019}, open);
  const double before_grasp = d.time;
  for (double g = open; w.events().grasps == 0 && g > open - 4; g -= 0.01) {
    double lo = config().joints[gripper].lower, hi = config().joints[gripper].upper;
    w.travel(gripper, lo, hi);
    d.step(std::max(g, lo));
  }
  // Then the grasp is the last change, after the descent
  ASSERT_EQ(w.events().grasps, 1U);
  EXPECT_GT(tracker.last_change_time(), before_grasp);
  EXPECT_NEAR(tracker.last_change_time(), d.time, 1e-12);
  // And the extremes hold the whole path: down to the grasp height, up to 15 cm
  ASSERT_TRUE(tracker.tool_seen());
  EXPECT_NEAR(tracker.tool_min().z(), 0.019, 1e-3);
  EXPECT_GE(tracker.tool_max().z(), 0.15 - 1e-3);
  // And a new load resets them
  tracker.loaded(d.time);
  EXPECT_FALSE(tracker.tool_seen());
  EXPECT_NEAR(tracker.scene_time(), d.time, 1e-12);
}

}  // namespace
}  // namespace armlab::hil
