// The contests' rules applied to the final state (docs/contests.md): one function per
// contest filling the report's lines, its full score and whether the task is complete;
// score() adds the time, the on-time bonus and the notes.
#include "armlab/host/score/score.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "armlab/common/contest_geometry.hpp"
#include "armlab/common/error.hpp"
#include "hil.pb.h"
#include "score_rules.hpp"

namespace armlab::host::task {

using namespace scoring;  // NOLINT: the rules' private vocabulary
using workspace::BlockSize;

std::vector<const Piece*> scoring::cubes_of(const std::vector<Piece>& pieces,
                                            std::optional<BlockSize> s) {
  std::vector<const Piece*> out;
  for (const Piece& p : pieces)
    if (p.cube() && (!s || p.size_class() == *s)) out.push_back(&p);
  return out;
}

namespace {

using contest::Contest;
using workspace::Shape;

std::string where(const Piece& p) {
  if (p.held) return "held";
  if (p.off_board) return "off the board";
  std::ostringstream o;
  o << "at (" << mm(p.centre.x()) << ", " << mm(p.centre.y()) << ")";
  return o.str();
}

// --- pick 'n sort --------------------------------------------------------------------
bool sorted(const Piece& p) {
  if (!p.resting() || p.centre.y() >= 0) return false;
  return p.size_class() == BlockSize::kSmall ? p.centre.x() < 0 : p.centre.x() > 0;
}

Judged pick_n_sort(const std::vector<Piece>& pieces) {
  Judged j;
  std::vector<const Piece*> wrong;
  for (const BlockSize s : {BlockSize::kSmall, BlockSize::kLarge}) {
    const auto cubes = cubes_of(pieces, s);
    if (cubes.empty()) continue;
    std::vector<const Piece*> ok;
    for (const Piece* p : cubes) (sorted(*p) ? ok : wrong).push_back(p);
    const bool small = s == BlockSize::kSmall;
    j.lines.push_back({std::string(small ? "small" : "large") + " blocks sorted to the " +
                           (small ? "left (x < 0)" : "right (x > 0)") + " in the -y half",
                       static_cast<int>(ok.size()),
                       rules::kSortPoints * static_cast<int>(ok.size()),
                       ok.empty() ? "" : "blocks " + id_list(ok)});
    j.full += rules::kSortPoints * static_cast<int>(cubes.size());
  }
  std::string detail;
  for (const Piece* p : wrong)
    detail += (detail.empty() ? "" : "; ") + std::to_string(p->id) + " " + where(*p);
  j.lines.push_back({"blocks not sorted", static_cast<int>(wrong.size()), 0, detail});
  j.complete = wrong.empty();
  return j;
}

// --- pick 'n stack -------------------------------------------------------------------
ScoreLine tool_box_line(const armlab::hil::v1::WorldState& truth, const contest::ToolBox& box,
                        Judged& j) {
  std::ostringstream rule;
  rule << "tool kept inside the tags' box (x " << mm(box.x_min) << ".." << mm(box.x_max) << ", y "
       << mm(box.y_min) << ".." << mm(box.y_max) << ", under " << mm(box.z_max) << ")";
  if (truth.tool_min_size() != 3 || truth.tool_max_size() != 3)
    return {rule.str(), 1, 0, "the arm has not moved since the scene was loaded"};
  const Eigen::Vector3d lo(truth.tool_min(0), truth.tool_min(1), truth.tool_min(2));
  const Eigen::Vector3d hi(truth.tool_max(0), truth.tool_max(1), truth.tool_max(2));
  std::string why;
  const auto check = [&why](bool bad, const std::string& text) {
    if (bad) why += (why.empty() ? "" : ", ") + text;
  };
  check(lo.x() < box.x_min, "x down to " + mm(lo.x()));
  check(hi.x() > box.x_max, "x up to " + mm(hi.x()));
  check(lo.y() < box.y_min, "y down to " + mm(lo.y()));
  check(hi.y() > box.y_max, "y up to " + mm(hi.y()));
  check(hi.z() > box.z_max, "z up to " + mm(hi.z()));
  if (why.empty()) return {rule.str(), 1, 0, ""};
  j.rule_broken = true;
  j.broken = "the tool left the box";
  return {rule.str(), 0, 0, "broken: the tool point went " + why + " (no on-time bonus)"};
}

Judged pick_n_stack(const std::vector<Piece>& pieces, const armlab::hil::v1::WorldState& truth,
                    const workspace::Board& board) {
  Judged j;
  std::vector<const Piece*> stacked, too_high, off_tag;  // cubes by where their stack stands
  for (const Stack& s : stacks_of(pieces)) {
    const bool on_tag = std::any_of(board.tags.begin(), board.tags.end(),
                                    [&](const auto& t) { return s.bottom().covers(t.centre); });
    auto& into = !on_tag ? off_tag : s.height <= rules::kMaxTagStack ? stacked : too_high;
    for (const Piece* p : s.pieces)
      if (p->cube()) into.push_back(p);
  }
  const auto n = [](const std::vector<const Piece*>& v) { return static_cast<int>(v.size()); };
  j.lines.push_back({"blocks in stacks of at most 3 on a tag", n(stacked),
                     rules::kStackPoints * n(stacked),
                     stacked.empty() ? "" : "blocks " + id_list(stacked)});
  if (!too_high.empty())
    j.lines.push_back(
        {"blocks in stacks higher than 3 on a tag", n(too_high), 0, "blocks " + id_list(too_high)});
  std::vector<const Piece*> elsewhere;  // off the tags, held or off the board
  for (const Piece* p : cubes_of(pieces, std::nullopt)) {
    if (std::find(stacked.begin(), stacked.end(), p) == stacked.end() &&
        std::find(too_high.begin(), too_high.end(), p) == too_high.end())
      elsewhere.push_back(p);
  }
  const int cubes = n(cubes_of(pieces, std::nullopt));
  j.lines.push_back({"blocks not on a tag", n(elsewhere), 0,
                     elsewhere.empty() ? "" : "blocks " + id_list(elsewhere)});
  j.lines.push_back(tool_box_line(truth, contest::tool_box(board), j));
  j.full = rules::kStackPoints * cubes;
  j.complete = n(stacked) == cubes;
  return j;
}

Judged judge(Contest c, int level, const std::vector<Piece>& pieces,
             const armlab::hil::v1::WorldState& truth, const workspace::Board& board) {
  switch (c) {
    case Contest::kPickNSort:
      return pick_n_sort(pieces);
    case Contest::kPickNStack:
      return pick_n_stack(pieces, truth, board);
    case Contest::kLineEmUp:
      return line_em_up(pieces, level);
    case Contest::kStackEmHigh:
      return stack_em_high(pieces, level);
    case Contest::kToTheSky:
      return to_the_sky(pieces);
  }
  return {};
}

int bonus_of(Contest c, int level) {
  if (c == Contest::kPickNSort) return rules::kSortBonusPerLevel * level;
  if (c == Contest::kPickNStack) return rules::kStackBonusPerLevel * level;
  return 0;
}

void add_bonus(ScoreReport& r, const Judged& j) {
  r.bonus_available = bonus_of(r.contest, r.level);
  if (r.bonus_available == 0) {
    r.bonus_detail = "this contest has no on-time bonus";
    return;
  }
  std::string missing;
  if (!r.on_time) missing = "over time";
  if (!j.complete) missing += std::string(missing.empty() ? "" : ", ") + "not every block scored";
  if (j.rule_broken) missing += (missing.empty() ? "" : ", ") + j.broken;
  r.bonus = missing.empty() ? r.bonus_available : 0;
  r.bonus_detail = missing.empty() ? "on time with every block scored" : "withheld: " + missing;
}

void add_notes(ScoreReport& r, const std::vector<Piece>& pieces,
               const armlab::hil::v1::WorldState& truth) {
  if (truth.has_contest() && (truth.contest().contest() != contest::to_string(r.contest) ||
                              static_cast<int>(truth.contest().level()) != r.level)) {
    r.notes.push_back("the board was generated for " + truth.contest().contest() + " level " +
                      std::to_string(truth.contest().level()));
  }
  for (const Piece& p : pieces) {
    if (p.held) r.notes.push_back("block " + std::to_string(p.id) + " is still held");
  }
}

}  // namespace

ScoreReport score(Contest c, int level, const armlab::hil::v1::WorldState& truth,
                  std::optional<double> elapsed_s, const workspace::Board& board) {
  contest::check_level(c, level);
  if (elapsed_s && !(std::isfinite(*elapsed_s) && *elapsed_s >= 0))
    throw Error("score: time " + std::to_string(*elapsed_s) + " s is not a finite time >= 0");
  ScoreReport r;
  r.contest = c;
  r.level = level;
  const std::vector<Piece> pieces = pieces_of(truth, r.notes);
  const Judged j = judge(c, level, pieces, truth, board);
  r.lines = j.lines;
  for (const ScoreLine& l : r.lines) r.points += l.points;
  r.time_given = elapsed_s.has_value();
  r.time_used = elapsed_s ? *elapsed_s : truth.last_change_time() - truth.scene_time();
  r.time_limit = contest::time_limit(c);
  r.on_time = r.time_used <= r.time_limit;
  add_bonus(r, j);
  r.total = r.points + r.bonus;
  r.full = j.full + r.bonus_available;
  add_notes(r, pieces, truth);
  return r;
}

ScoreReport score(Contest c, int level, const armlab::hil::v1::WorldState& truth,
                  std::optional<double> elapsed_s) {
  return score(c, level, truth, elapsed_s, workspace::load_board(workspace::default_board_path()));
}

}  // namespace armlab::host::task
