// Line 'em up (docs/contests.md): one line per size, rainbow order, centres within 3 cm of
// it, shorter than 30 cm; a neat line; the distractors kept out of the lines at level 3.
#include <algorithm>
#include <cmath>

#include "score_rules.hpp"

namespace armlab::host::task::scoring {

namespace {

using workspace::BlockSize;

struct SizeLine {
  std::optional<Line> line;
  std::vector<const Piece*> members;  // along the line
  bool complete = false;              // every cube of the size is in it
};

// Why a found line is not neat ("" when it is).
std::string not_neat(const SizeLine& s, const std::vector<bool>& order) {
  if (!s.complete) return "not every block of the size is in the line";
  if (std::count(order.begin(), order.end(), false) > 0) return "not in rainbow order";
  if (s.line->worst > rules::kNeatTolerance)
    return "a centre is " + mm(s.line->worst) + " from the line (neat: within " +
           mm(rules::kNeatTolerance) + ")";
  const double along = std::atan2(s.line->direction.y(), s.line->direction.x());
  for (const Piece* p : s.members) {
    if (std::abs(std::remainder(p->yaw - along, M_PI / 2)) > rules::kNeatYaw)
      return "block " + std::to_string(p->id) + " is turned more than 10 deg from the line";
  }
  return "";
}

SizeLine judge_size(const std::vector<Piece>& pieces, BlockSize size, Judged& j) {
  const std::vector<const Piece*> cubes = cubes_of(pieces, size);
  std::vector<const Piece*> candidates;
  for (const Piece* p : cubes)
    if (p->resting() && p->level == 0) candidates.push_back(p);
  const std::string name = size == BlockSize::kLarge ? "large line" : "small line";
  const int n = static_cast<int>(cubes.size());
  j.full += rules::kLineInOrder * n + rules::kNeatLine;
  SizeLine s;
  s.line = find_line(candidates, rules::kLineTolerance, rules::kLineMaxLength);
  if (s.line && s.line->members.size() < rules::kMinLine) s.line.reset();
  if (!s.line) {
    j.lines.push_back(
        {name + ": blocks in rainbow order", 0, 0, "no line of three or more blocks"});
    return s;
  }
  std::vector<int> colours;
  for (std::size_t i : s.line->members) {
    s.members.push_back(candidates[i]);
    colours.push_back(static_cast<int>(candidates[i]->colour));
  }
  s.complete = s.members.size() == cubes.size();
  const std::vector<bool> order = in_rainbow_order(colours);
  std::vector<const Piece*> in, out, missing;
  for (std::size_t k = 0; k < s.members.size(); ++k) (order[k] ? in : out).push_back(s.members[k]);
  for (const Piece* p : cubes)
    if (std::find(s.members.begin(), s.members.end(), p) == s.members.end()) missing.push_back(p);
  const auto count = [](const auto& v) { return static_cast<int>(v.size()); };
  j.lines.push_back({name + ": blocks in rainbow order", count(in), rules::kLineInOrder * count(in),
                     "blocks " + id_list(in) + ", line " + mm(s.line->length) + " long"});
  j.lines.push_back({name + ": lined up out of order", count(out),
                     rules::kLineOutOfOrder * count(out),
                     out.empty() ? "" : "blocks " + id_list(out)});
  if (!missing.empty())
    j.lines.push_back(
        {name + ": blocks not in the line", count(missing), 0, "blocks " + id_list(missing)});
  const std::string why = not_neat(s, order);
  j.lines.push_back(
      {name + ": neat", why.empty() ? 1 : 0, why.empty() ? rules::kNeatLine : 0, why});
  return s;
}

double distance_to_segment(const Line& l, const Eigen::Vector2d& p) {
  const double t = std::clamp((p - l.point).dot(l.direction), l.t_min, l.t_max);
  return (p - (l.point + t * l.direction)).norm();
}

ScoreLine distractors_line(const std::vector<Piece>& pieces, const std::vector<SizeLine>& lines) {
  std::string why;
  const auto add = [&why](const std::string& s) { why += (why.empty() ? "" : "; ") + s; };
  if (std::any_of(lines.begin(), lines.end(), [](const SizeLine& s) { return !s.complete; }))
    add("the lines are not complete");
  for (const Piece& p : pieces) {
    if (p.cube()) continue;
    const std::string d = std::string(to_string(p.shape)) + " " + std::to_string(p.id);
    if (p.off_board) add(d + " was knocked off the board");
    if (p.held) add(d + " is held");
    for (const SizeLine& s : lines) {
      if (s.line && p.resting() &&
          distance_to_segment(*s.line, p.centre.head<2>()) <= rules::kLineTolerance)
        add(d + " is within " + mm(rules::kLineTolerance) + " of a line");
    }
  }
  const bool ok = why.empty();
  return {"distractors handled (none within 30 mm of a line, none off the board, lines complete)",
          ok ? 1 : 0, ok ? rules::kDistractorsHandled : 0, why};
}

}  // namespace

Judged line_em_up(const std::vector<Piece>& pieces, int level) {
  Judged j;
  std::vector<SizeLine> lines;
  for (const BlockSize size : {BlockSize::kLarge, BlockSize::kSmall}) {
    if (!cubes_of(pieces, size).empty()) lines.push_back(judge_size(pieces, size, j));
  }
  if (level == 3) {
    j.lines.push_back(distractors_line(pieces, lines));
    j.full += rules::kDistractorsHandled;
  }
  int points = 0;
  for (const ScoreLine& l : j.lines) points += l.points;
  j.complete = points == j.full;
  return j;
}

}  // namespace armlab::host::task::scoring
