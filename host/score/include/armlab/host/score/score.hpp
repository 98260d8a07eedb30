// A contest's score from the twin's ground truth (armlab-hil's WorldState), by the rules of
// CONTESTS.md as docs/contests.md reads them. Only the final state counts (where the blocks
// rest, never where a planner meant to put them), with the scene's times and the tool's
// extremes the twin tracked; every block counts as moved autonomously.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "armlab/common/contests.hpp"
#include "armlab/common/workspace.hpp"

namespace armlab::hil::v1 {
class WorldState;
}  // namespace armlab::hil::v1

namespace armlab::host::task {

// The rules' figures (CONTESTS.md), and the tolerances docs/contests.md gives them.
namespace rules {
inline constexpr int kSortPoints = 30;          // per block sorted
inline constexpr int kSortBonusPerLevel = 10;   // on time, every block sorted
inline constexpr int kStackPoints = 40;         // per block in a stack on a tag
inline constexpr int kStackBonusPerLevel = 20;  // on time, every block stacked, box kept
inline constexpr int kMaxTagStack = 3;          // blocks
inline constexpr int kLineInOrder = 30, kLineOutOfOrder = 10, kNeatLine = 20;
inline constexpr int kDistractorsHandled = 100;
inline constexpr std::size_t kMinLine = 3;      // blocks in a line (any two are in one)
inline constexpr double kLineTolerance = 0.03;  // [m] centre from the line
inline constexpr double kLineMaxLength = 0.30;  // [m] outer edge to outer edge
inline constexpr double kNeatTolerance = 0.01;  // [m] centre from the line in a neat one
inline constexpr double kNeatYaw = 0.1745;      // [rad] 10 deg, a block's faces to the line
inline constexpr int kStackLevelPoints = 10;    // block n (1 = bottom) is worth 10 n
inline constexpr int kOrderedStack = 40;
inline constexpr int kArches = 100;
inline constexpr double kUpright = 0.1745;  // [rad] a shape's z axis from world z
inline constexpr int kSkyFirst = 30, kSkyAfter = 50, kSkyFirstCount = 8;
}  // namespace rules

struct ScoreLine {
  std::string rule;    // what is counted, e.g. "large blocks sorted to the right"
  int count = 0;       // how many met it
  int points = 0;      // what they earned
  std::string detail;  // which blocks, or why not
};

struct ScoreReport {
  contest::Contest contest = contest::Contest::kPickNSort;
  int level = 1;
  std::vector<ScoreLine> lines;  // rule by rule, the on-time bonus not among them
  int points = 0;                // the lines' sum
  int bonus = 0;                 // the on-time bonus earned
  int bonus_available = 0;       // the level's on-time bonus (0 where the contest has none)
  std::string bonus_detail;      // why it was earned or not
  int total = 0;                 // points + bonus
  int full = 0;                  // the most this board can earn, the bonus included
  double time_used = 0;          // [s]
  bool time_given = false;       // time_used is the caller's, not the truth's
  double time_limit = 0;         // [s] contest::time_limit
  bool on_time = false;          // time_used <= time_limit
  std::vector<std::string> notes;
};

// Scores `truth` as contest `c` at `level` (contest::check_level; throws armlab::Error
// naming a bad level). The time used is `elapsed_s` when given [s], else the truth's
// last_change_time - scene_time. The board's tags (pick 'n stack) come from `board`, or
// config/board.yaml (workspace::load_board) in the first form.
[[nodiscard]] ScoreReport score(contest::Contest c, int level,
                                const armlab::hil::v1::WorldState& truth,
                                std::optional<double> elapsed_s);
[[nodiscard]] ScoreReport score(contest::Contest c, int level,
                                const armlab::hil::v1::WorldState& truth,
                                std::optional<double> elapsed_s, const workspace::Board& board);

// One JSON object (contest, level, lines [{rule, count, points, detail}], points, bonus,
// bonus_available, bonus_detail, total, full, time_s, time_given, time_limit_s, on_time,
// notes); and the same as lines of text for people.
[[nodiscard]] std::string to_json(const ScoreReport& report);
[[nodiscard]] std::string to_text(const ScoreReport& report);

}  // namespace armlab::host::task
