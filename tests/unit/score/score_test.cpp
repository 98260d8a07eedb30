// Contest scoring from constructed ground truth (host/task/score.hpp, docs/contests.md):
// full scores, each partial case, over time and pick 'n stack's tool box.
#include "armlab/host/score/score.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "armlab/common/error.hpp"
#include "hil.pb.h"

namespace armlab::host::task {
namespace {

using contest::Contest;
namespace pb = armlab::hil::v1;
constexpr double S = 0.025, L = 0.038;  // [m]

const workspace::Board& board() {
  static const workspace::Board b =
      workspace::load_board(std::string(ARMLAB_SOURCE_DIR) + "/config/board.yaml");
  return b;
}

struct Put {
  int id;
  std::string colour;
  double size;
  double x, y;
  int level = 0;
  int support = -1;
  std::string shape = "cube";
  double yaw = 0;
  double tilt = 0;  // [rad] about world x
};

// A truth with blocks resting as given (z from the levels, sizes stacked), scene loaded at
// 10 s, last changed at 10 + `used` s, the tool kept inside pick 'n stack's box.
class Truth {
 public:
  explicit Truth(double used = 60) {
    w_.set_scene_time(10);
    w_.set_last_change_time(10 + used);
    tool({-0.2, 0.0, 0.02}, {0.2, 0.25, 0.2});
  }
  Truth& add(const Put& p) {
    pb::BlockState* b = w_.add_blocks();
    b->set_id(p.id);
    b->set_shape(p.shape);
    b->set_colour(p.colour);
    b->set_size(p.size);
    b->set_x(p.x);
    b->set_y(p.y);
    b->set_z(p.level * p.size + p.size / 2);
    b->set_yaw(p.yaw);
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(p.tilt, Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(p.yaw, Eigen::Vector3d::UnitZ()))
                                  .toRotationMatrix();
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) b->add_rotation(r(i, k));
    b->set_level(p.level);
    b->set_support(p.support);
    return *this;
  }
  pb::BlockState& last() { return *w_.mutable_blocks(w_.blocks_size() - 1); }
  Truth& tool(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    w_.clear_tool_min();
    w_.clear_tool_max();
    for (int i = 0; i < 3; ++i) {
      w_.add_tool_min(lo[i]);
      w_.add_tool_max(hi[i]);
    }
    return *this;
  }
  [[nodiscard]] const pb::WorldState& state() const { return w_; }

 private:
  pb::WorldState w_;
};

const char* const kRainbow[] = {"red", "orange", "yellow", "green", "blue", "violet"};

ScoreReport run(Contest c, int level, const Truth& t, std::optional<double> time = std::nullopt) {
  return score(c, level, t.state(), time, board());
}

const ScoreLine& line(const ScoreReport& r, const std::string& starts) {
  for (const ScoreLine& l : r.lines)
    if (l.rule.rfind(starts, 0) == 0) return l;
  throw std::runtime_error("no line '" + starts + "' in\n" + to_text(r));
}

// ---------------------------------------------------------------------------------------
// Pick 'n sort

Truth sorted_level2(double used = 60) {
  Truth t(used);
  for (int i = 0; i < 3; ++i) {
    t.add({i + 1, kRainbow[i], S, -0.15 - 0.04 * i, -0.10});
    t.add({i + 4, kRainbow[i + 3], L, 0.15 + 0.05 * i, -0.10});
  }
  return t;
}

TEST(PickNSortScore, EveryBlockSortedOnTimeIsFullScore) {
  const ScoreReport r = run(Contest::kPickNSort, 2, sorted_level2());
  EXPECT_EQ(line(r, "small blocks sorted").count, 3) << to_text(r);
  EXPECT_EQ(line(r, "large blocks sorted").points, 90) << to_text(r);
  EXPECT_EQ(line(r, "blocks not sorted").count, 0) << to_text(r);
  EXPECT_EQ(r.bonus, 20);
  EXPECT_EQ(r.total, 200) << to_text(r);
  EXPECT_EQ(r.full, 200);
  EXPECT_NEAR(r.time_used, 60, 1e-9);  // last change - scene load
  EXPECT_FALSE(r.time_given);
  EXPECT_NEAR(r.time_limit, 180, 1e-9);
}

TEST(PickNSortScore, WrongSideStillInFrontHeldAndStackedBlocksScoreAsTheRulesSay) {
  Truth t;
  t.add({1, "red", S, -0.15, -0.10});          // sorted
  t.add({2, "green", L, -0.15, -0.05});        // large on the left: wrong side
  t.add({3, "blue", L, 0.15, 0.20});           // still in the +y half
  t.add({4, "orange", L, 0.20, -0.10});        // sorted
  t.add({5, "yellow", S, 0.20, -0.10, 1, 4});  // small on a large, right side: wrong
  t.add({6, "violet", S, -0.20, -0.10});       // sorted, but ...
  t.last().set_held(true);                     // ... still held
  t.last().set_level(-1);
  t.add({7, "red", S, -0.10, -0.10});  // small on a small on the left: sorted
  t.add({8, "violet", S, -0.10, -0.10, 1, 7});
  const ScoreReport r = run(Contest::kPickNSort, 3, t);
  EXPECT_EQ(line(r, "small blocks sorted").count, 3) << to_text(r);
  EXPECT_EQ(line(r, "large blocks sorted").count, 1) << to_text(r);
  EXPECT_EQ(line(r, "blocks not sorted").count, 4) << to_text(r);
  EXPECT_EQ(r.points, 120);
  EXPECT_EQ(r.bonus, 0) << "not every block sorted";
  EXPECT_NE(r.bonus_detail.find("not every block scored"), std::string::npos) << r.bonus_detail;
  EXPECT_EQ(r.full, 8 * 30 + 30);
  ASSERT_FALSE(r.notes.empty());
  EXPECT_NE(r.notes.back().find("block 6 is still held"), std::string::npos);
}

TEST(PickNSortScore, OverTimeLosesOnlyTheBonusAndAGivenTimeWins) {
  const ScoreReport late = run(Contest::kPickNSort, 2, sorted_level2(181));
  EXPECT_FALSE(late.on_time);
  EXPECT_EQ(late.bonus, 0);
  EXPECT_EQ(late.total, 180) << to_text(late);
  EXPECT_NE(late.bonus_detail.find("over time"), std::string::npos);
  // The caller's time replaces the truth's
  const ScoreReport given = run(Contest::kPickNSort, 2, sorted_level2(181), 179.5);
  EXPECT_TRUE(given.time_given);
  EXPECT_TRUE(given.on_time);
  EXPECT_EQ(given.total, 200);
  EXPECT_EQ(run(Contest::kPickNSort, 2, sorted_level2(), 180.0).bonus, 20)
      << "the limit is on time";
  // The untouched board scores nothing
  Truth start;
  start.add({1, "red", L, 0.1, 0.2}).add({2, "green", L, -0.1, 0.2}).add({3, "blue", L, 0, 0.25});
  EXPECT_EQ(run(Contest::kPickNSort, 1, start).total, 0);
}

// ---------------------------------------------------------------------------------------
// Pick 'n stack (tags at (-0.25, -0.025), (0.25, -0.025), (0.25, 0.275), (-0.25, 0.275))

Truth stacked_on_tags(double used = 60) {
  Truth t(used);
  for (int k = 0; k < 3; ++k) {
    t.add({k + 1, kRainbow[k], L, -0.248, -0.024, k, k == 0 ? -1 : k, "cube", 0.3});
    t.add({k + 4, kRainbow[k + 3], L, 0.251, -0.027, k, k == 0 ? -1 : k + 3});
  }
  return t;
}

TEST(PickNStackScore, TwoStacksOfThreeOnTagsOnTimeInsideTheBoxIsFullScore) {
  const ScoreReport r = run(Contest::kPickNStack, 1, stacked_on_tags());
  EXPECT_EQ(line(r, "blocks in stacks of at most 3 on a tag").count, 6) << to_text(r);
  EXPECT_EQ(line(r, "tool kept inside").count, 1) << to_text(r);
  EXPECT_EQ(r.bonus, 20);
  EXPECT_EQ(r.total, 260) << to_text(r);
  EXPECT_EQ(r.full, 260);
  EXPECT_EQ(run(Contest::kPickNStack, 3, stacked_on_tags()).total, 240 + 60);
}

TEST(PickNStackScore, AStackTooHighOrOffTheTagsEarnsNothing) {
  Truth t;
  for (int k = 0; k < 4; ++k) t.add({k + 1, kRainbow[k], S, 0.25, -0.025, k, k == 0 ? -1 : k});
  t.add({5, "blue", L, -0.25, 0.275});         // alone on a tag: a stack of one
  t.add({6, "violet", L, -0.25 + 0.05, 0.0});  // beside a tag, its centre not covered
  const ScoreReport r = run(Contest::kPickNStack, 2, t);
  EXPECT_EQ(line(r, "blocks in stacks of at most 3 on a tag").count, 1) << to_text(r);
  EXPECT_EQ(line(r, "blocks in stacks higher than 3").count, 4) << to_text(r);
  EXPECT_EQ(line(r, "blocks not on a tag").count, 1) << to_text(r);
  EXPECT_EQ(r.total, 40);
  EXPECT_EQ(r.bonus, 0);
}

TEST(PickNStackScore, TheToolLeavingTheBoxIsNamedAndCostsTheBonus) {
  // The box: the tags' printed squares (72 mm) bound x -286..286 mm, y -61..311 mm
  Truth high = stacked_on_tags();
  high.tool({-0.2, 0.0, 0.02}, {0.2, 0.25, 0.32});
  const ScoreReport r = run(Contest::kPickNStack, 2, high);
  EXPECT_EQ(line(r, "tool kept inside").count, 0) << to_text(r);
  EXPECT_NE(line(r, "tool kept inside").detail.find("z up to 320 mm"), std::string::npos)
      << line(r, "tool kept inside").detail;
  EXPECT_EQ(r.bonus, 0);
  EXPECT_NE(r.bonus_detail.find("the tool left the box"), std::string::npos) << r.bonus_detail;
  EXPECT_EQ(r.total, 240) << "the blocks' points stand";
  Truth wide = stacked_on_tags();
  wide.tool({-0.30, -0.07, 0.02}, {0.2, 0.25, 0.2});
  const std::string why = line(run(Contest::kPickNStack, 1, wide), "tool kept inside").detail;
  EXPECT_NE(why.find("x down to -300 mm"), std::string::npos) << why;
  EXPECT_NE(why.find("y down to -70 mm"), std::string::npos) << why;
  // Just inside the printed tags' edges is kept
  Truth edge = stacked_on_tags();
  edge.tool({-0.285, -0.060, 0.01}, {0.285, 0.310, 0.30});
  EXPECT_EQ(run(Contest::kPickNStack, 1, edge).bonus, 20);
  // And an arm that never moved kept to the box
  Truth still = stacked_on_tags();
  pb::WorldState s = still.state();
  s.clear_tool_min();
  s.clear_tool_max();
  EXPECT_EQ(score(Contest::kPickNStack, 1, s, std::nullopt, board()).bonus, 20);
}

// ---------------------------------------------------------------------------------------
// Line 'em up

void large_line(Truth& t, int first_id, double y, double spacing = 0.045,
                const std::vector<int>& order = {0, 1, 2, 3, 4, 5}) {
  for (int k = 0; k < 6; ++k)
    t.add({first_id + k, kRainbow[order[static_cast<std::size_t>(k)]], L, -0.12 + spacing * k, y});
}
void small_line(Truth& t, int first_id, double y) {
  for (int k = 0; k < 6; ++k)
    t.add({first_id + k, kRainbow[5 - k], S, 0.10 - 0.032 * k, y, 0, -1, "cube", 0.02});
}

TEST(LineEmUpScore, TwoNeatRainbowLinesAreFullScore) {
  Truth t;
  large_line(t, 1, 0.15);
  small_line(t, 7, 0.25);  // read right to left: rainbow order either way
  const ScoreReport r = run(Contest::kLineEmUp, 2, t);
  EXPECT_EQ(line(r, "large line: blocks in rainbow order").count, 6) << to_text(r);
  EXPECT_EQ(line(r, "small line: blocks in rainbow order").count, 6) << to_text(r);
  EXPECT_EQ(line(r, "large line: neat").points, 20) << to_text(r);
  EXPECT_EQ(line(r, "small line: neat").points, 20) << to_text(r);
  EXPECT_EQ(r.total, 400) << to_text(r);
  EXPECT_EQ(r.full, 400);
  EXPECT_EQ(r.bonus_available, 0);
}

TEST(LineEmUpScore, OutOfOrderOffTheLineAndTooLongAreCountedApart) {
  // Given a large line with two colours swapped
  Truth swapped;
  large_line(swapped, 1, 0.15, 0.045, {0, 2, 1, 3, 4, 5});
  const ScoreReport r = run(Contest::kLineEmUp, 1, swapped);
  EXPECT_EQ(line(r, "large line: blocks in rainbow order").count, 5) << to_text(r);
  EXPECT_EQ(line(r, "large line: lined up out of order").points, 10) << to_text(r);
  EXPECT_EQ(line(r, "large line: neat").points, 0);
  EXPECT_EQ(r.total, 160);
  // Given one centre 45 mm off the line (the fit through all six would pass 37 mm from it)
  Truth off;
  large_line(off, 1, 0.15);
  off.add({7, "red", S, 0.3, 0.3});
  pb::WorldState s = off.state();
  s.mutable_blocks(2)->set_y(0.15 + 0.045);
  const ScoreReport o = score(Contest::kLineEmUp, 1, s, std::nullopt, board());
  EXPECT_EQ(line(o, "large line: blocks in rainbow order").count, 5) << to_text(o);
  EXPECT_EQ(line(o, "large line: blocks not in the line").count, 1) << to_text(o);
  // One centre 20 mm off is in the line but not neat
  s.mutable_blocks(2)->set_y(0.15 + 0.020);
  const ScoreReport n = score(Contest::kLineEmUp, 1, s, std::nullopt, board());
  EXPECT_EQ(line(n, "large line: blocks in rainbow order").count, 6) << to_text(n);
  EXPECT_EQ(line(n, "large line: neat").count, 0) << to_text(n);
  // Given 60 mm spacing: six blocks make 338 mm, so at most five form a line (278 mm)
  Truth longer;
  large_line(longer, 1, 0.15, 0.06);
  const ScoreReport l = run(Contest::kLineEmUp, 1, longer);
  EXPECT_EQ(line(l, "large line: blocks in rainbow order").count, 5) << to_text(l);
  // Turned blocks are lined up but not neat
  Truth turned;
  large_line(turned, 1, 0.15);
  pb::WorldState ts = turned.state();
  ts.mutable_blocks(2)->set_yaw(0.5);
  EXPECT_EQ(line(score(Contest::kLineEmUp, 1, ts, std::nullopt, board()), "large line: neat").count,
            0);
  // Two blocks are no line: any two are in one
  Truth two;
  two.add({1, "red", L, 0.0, 0.2}).add({2, "orange", L, 0.05, 0.2});
  EXPECT_EQ(run(Contest::kLineEmUp, 1, two).total, 0) << to_text(run(Contest::kLineEmUp, 1, two));
  // A stacked block is not in a line
  Truth stacked;
  large_line(stacked, 1, 0.15);
  pb::WorldState ss = stacked.state();
  ss.mutable_blocks(5)->set_level(1);
  ss.mutable_blocks(5)->set_support(5);
  EXPECT_EQ(line(score(Contest::kLineEmUp, 1, ss, std::nullopt, board()),
                 "large line: blocks in rainbow order")
                .count,
            5);
}

TEST(LineEmUpScore, DistractorsAwayFromTheLinesAndOnTheBoardEarnTheHundred) {
  Truth t;
  large_line(t, 1, 0.15);
  small_line(t, 7, 0.25);
  t.add({13, "red", 0.035, 0.25, 0.05, 0, -1, "cylinder"});
  t.add({14, "blue", 0.035, -0.25, 0.05, 0, -1, "arch"});
  const ScoreReport r = run(Contest::kLineEmUp, 3, t);
  EXPECT_EQ(line(r, "distractors handled").points, 100) << to_text(r);
  EXPECT_EQ(r.total, 500);
  EXPECT_EQ(r.full, 500);
  // A distractor 25 mm from the large line's end
  pb::WorldState near = t.state();
  near.mutable_blocks(12)->set_x(0.105 + 0.019 + 0.025);
  near.mutable_blocks(12)->set_y(0.15);
  const ScoreReport n = score(Contest::kLineEmUp, 3, near, std::nullopt, board());
  EXPECT_EQ(line(n, "distractors handled").points, 0) << to_text(n);
  EXPECT_NE(line(n, "distractors handled").detail.find("cylinder 13 is within 30 mm of a line"),
            std::string::npos)
      << line(n, "distractors handled").detail;
  // One knocked off the board
  pb::WorldState off = t.state();
  off.mutable_blocks(13)->set_off_board(true);
  off.mutable_blocks(13)->set_level(-1);
  EXPECT_NE(line(score(Contest::kLineEmUp, 3, off, std::nullopt, board()), "distractors handled")
                .detail.find("arch 14 was knocked off the board"),
            std::string::npos);
  // Before any line is made, the distractors are not yet handled
  Truth start;
  for (int k = 0; k < 6; ++k)
    start.add({k + 1, kRainbow[k], L, -0.3 + 0.1 * k, 0.1 + 0.03 * (k % 2) + 0.05 * k});
  start.add({7, "red", 0.035, 0.25, 0.05, 0, -1, "cylinder"});
  EXPECT_EQ(line(run(Contest::kLineEmUp, 3, start), "distractors handled").points, 0);
}

// ---------------------------------------------------------------------------------------
// Stack 'em high

void rainbow_stack(Truth& t, int first_id, double size, double x, double y,
                   const std::string& shape = "cube", int n = 6,
                   const std::vector<int>& order = {0, 1, 2, 3, 4, 5}) {
  for (int k = 0; k < n; ++k)
    t.add({first_id + k, kRainbow[order[static_cast<std::size_t>(k)]], size, x, y, k,
           k == 0 ? -1 : first_id + k - 1, shape});
}

TEST(StackEmHighScore, RainbowStacksAreFullScoreAtEachLevel) {
  Truth l1;
  rainbow_stack(l1, 1, L, 0.1, 0.2);
  const ScoreReport r1 = run(Contest::kStackEmHigh, 1, l1);
  EXPECT_EQ(r1.total, 210 + 40) << to_text(r1);
  EXPECT_EQ(r1.full, 250);
  Truth l2;
  rainbow_stack(l2, 1, L, 0.1, 0.2);
  rainbow_stack(l2, 7, S, -0.1, 0.2);
  EXPECT_EQ(run(Contest::kStackEmHigh, 2, l2).total, 500);
  Truth l3;
  rainbow_stack(l3, 1, S, 0.1, 0.2);
  rainbow_stack(l3, 7, L, -0.1, 0.2, "arch", 3);
  for (int k = 3; k < 6; ++k) l3.add({7 + k, kRainbow[k], L, -0.1, 0.2, k, 6 + k, "semicircle"});
  const ScoreReport r3 = run(Contest::kStackEmHigh, 3, l3);
  EXPECT_EQ(line(r3, "semicircles and arches").points, 100) << to_text(r3);
  EXPECT_EQ(r3.total, 600) << to_text(r3);
  EXPECT_EQ(r3.full, 600);
}

TEST(StackEmHighScore, PartialStacksEarnByHeightAndOrderAndTheArchesNeedAllUpright) {
  // Red, orange, yellow: 10 + 20 + 30 and in order from red
  Truth part;
  rainbow_stack(part, 1, L, 0.1, 0.2, "cube", 3);
  for (int k = 3; k < 6; ++k) part.add({k + 1, kRainbow[k], L, -0.1 + 0.05 * k, 0.3});
  EXPECT_EQ(run(Contest::kStackEmHigh, 1, part).total, 60 + 40);
  // Red, yellow, orange: the height's points only
  Truth wrong;
  rainbow_stack(wrong, 1, L, 0.1, 0.2, "cube", 3, {0, 2, 1});
  EXPECT_EQ(run(Contest::kStackEmHigh, 1, wrong).total, 60);
  // Orange at the bottom: not from red
  Truth high;
  rainbow_stack(high, 1, L, 0.1, 0.2, "cube", 2, {1, 0});
  EXPECT_EQ(run(Contest::kStackEmHigh, 1, high).total, 30);
  // Blocks alone on the board are no stack
  Truth alone;
  for (int k = 0; k < 6; ++k) alone.add({k + 1, kRainbow[k], L, -0.2 + 0.07 * k, 0.2});
  EXPECT_EQ(run(Contest::kStackEmHigh, 1, alone).total, 0);
  // Mixed sizes in rainbow order: height points, but not one kind
  Truth mixed;
  mixed.add({1, "red", L, 0.1, 0.2}).add({2, "orange", S, 0.1, 0.2, 1, 1});
  EXPECT_EQ(run(Contest::kStackEmHigh, 2, mixed).total, 30);
  // An arch lying on its side
  Truth tilted;
  rainbow_stack(tilted, 1, L, -0.1, 0.2, "arch");
  pb::WorldState s = tilted.state();
  s.mutable_blocks(5)->clear_rotation();
  const Eigen::Matrix3d side = Eigen::AngleAxisd(1.2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) s.mutable_blocks(5)->add_rotation(side(i, k));
  const ScoreReport r = score(Contest::kStackEmHigh, 3, s, std::nullopt, board());
  EXPECT_EQ(line(r, "semicircles and arches").points, 0) << to_text(r);
  EXPECT_NE(line(r, "semicircles and arches").detail.find("not upright"), std::string::npos);
}

// ---------------------------------------------------------------------------------------
// To the sky

TEST(ToTheSkyScore, TheTallestStackEarnsThirtyForEachOfTheFirstEightThenFifty) {
  Truth t;
  for (int k = 0; k < 10; ++k) t.add({k + 1, kRainbow[k % 6], S, 0.1, 0.2, k, k == 0 ? -1 : k});
  for (int k = 0; k < 3; ++k) t.add({11 + k, "red", S, -0.1, 0.2, k, k == 0 ? -1 : 10 + k});
  for (int k = 0; k < 11; ++k) t.add({14 + k, "blue", S, -0.3 + 0.03 * k, 0.3});
  const ScoreReport r = run(Contest::kToTheSky, 1, t);
  EXPECT_EQ(line(r, "tallest stack: its first 8").points, 240) << to_text(r);
  EXPECT_EQ(line(r, "tallest stack: blocks above the 8th").count, 2);
  EXPECT_EQ(r.total, 340);
  EXPECT_EQ(r.full, 240 + 16 * 50);
  Truth flat;
  flat.add({1, "red", S, 0.1, 0.2}).add({2, "red", S, -0.1, 0.2});
  EXPECT_EQ(run(Contest::kToTheSky, 1, flat).total, 0);
}

// ---------------------------------------------------------------------------------------
// The report

TEST(ScoreReport, JsonCarriesTheLinesAndBadInputIsRefusedNamingIt) {
  const ScoreReport r = run(Contest::kPickNSort, 2, sorted_level2());
  const auto j = nlohmann::json::parse(to_json(r));
  EXPECT_EQ(j.at("contest"), "pick-n-sort");
  EXPECT_EQ(j.at("total"), 200);
  EXPECT_EQ(j.at("bonus"), 20);
  EXPECT_EQ(j.at("lines").size(), r.lines.size());
  EXPECT_EQ(j.at("lines")[0].at("points"), 90);
  EXPECT_DOUBLE_EQ(j.at("time_s").get<double>(), 60.0);
  EXPECT_EQ(j.at("on_time"), true);
  EXPECT_NE(to_text(r).find("total 200 of 200"), std::string::npos) << to_text(r);
  try {
    (void)run(Contest::kPickNSort, 4, sorted_level2());
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("has no level 4"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)run(Contest::kPickNSort, 1, sorted_level2(), -1.0), Error);
  EXPECT_THROW((void)run(Contest::kPickNSort, 1, sorted_level2(), std::nan("")), Error);
  // A board generated for another contest is noted
  pb::WorldState other = sorted_level2().state();
  other.mutable_contest()->set_contest("line-em-up");
  other.mutable_contest()->set_level(1);
  const ScoreReport n = score(Contest::kPickNSort, 2, other, std::nullopt, board());
  ASSERT_FALSE(n.notes.empty());
  EXPECT_NE(n.notes.front().find("generated for line-em-up level 1"), std::string::npos);
}

}  // namespace
}  // namespace armlab::host::task
