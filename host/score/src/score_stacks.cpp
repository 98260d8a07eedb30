// Stack 'em high and to the sky (docs/contests.md): stacks of two or more, block n (1 = the
// bottom) worth 10 n, rainbow order from red at the bottom, level 3's semicircles and
// arches; the tallest stack's blocks.
#include <algorithm>
#include <sstream>

#include "score_rules.hpp"

namespace armlab::host::task::scoring {

namespace {

using workspace::BlockSize;
using workspace::Shape;

bool stackable_shape(const Piece& p) {
  return p.shape == Shape::kSemicircle || p.shape == Shape::kArch;
}

// One kind all through: cubes of one size class, or shapes only.
bool one_kind(const Stack& s) {
  const Piece& b = s.bottom();
  return std::all_of(s.pieces.begin(), s.pieces.end(), [&](const Piece* p) {
    return p->cube() == b.cube() && (!p->cube() || p->size_class() == b.size_class());
  });
}

bool rainbow_from_red(const Stack& s) {
  if (!s.column() || !one_kind(s)) return false;
  for (std::size_t k = 0; k < s.pieces.size(); ++k) {
    if (k >= workspace::kColours.size() || s.pieces[k]->colour != workspace::kColours[k])
      return false;
  }
  return true;
}

std::string bottom_to_top(const Stack& s) {
  std::ostringstream o;
  o << "bottom to top:";
  for (const Piece* p : s.pieces) o << " " << p->id << " " << to_string(p->colour);
  return o.str();
}

// 10 + 20 + ... + 10 n, and the ordered-stack bonus, for a group of n that can stack.
int group_full(int n) {
  return n < 2 ? 0 : rules::kStackLevelPoints * n * (n + 1) / 2 + rules::kOrderedStack;
}

ScoreLine arches_line(const std::vector<Piece>& pieces, const std::vector<Stack>& stacks) {
  std::vector<const Piece*> shapes;
  for (const Piece& p : pieces)
    if (stackable_shape(p)) shapes.push_back(&p);
  std::string why = shapes.empty() ? "no semicircles or arches on the board" : "";
  if (why.empty()) {
    const auto all_in = [&](const Stack& s) {
      return std::all_of(shapes.begin(), shapes.end(), [&](const Piece* p) {
        return std::find(s.pieces.begin(), s.pieces.end(), p) != s.pieces.end();
      });
    };
    const auto it = std::find_if(stacks.begin(), stacks.end(), all_in);
    if (it == stacks.end())
      why = "not all of them in one stack";
    else if (std::any_of(it->pieces.begin(), it->pieces.end(),
                         [](const Piece* p) { return p->cube(); }))
      why = "cubes in their stack";
    else if (!std::all_of(shapes.begin(), shapes.end(),
                          [](const Piece* p) { return p->upright(rules::kUpright); }))
      why = "one of them is not upright";
  }
  return {"semicircles and arches in one stack of their own, upright", why.empty() ? 1 : 0,
          why.empty() ? rules::kArches : 0, why};
}

}  // namespace

Judged stack_em_high(const std::vector<Piece>& pieces, int level) {
  Judged j;
  std::vector<Stack> stacks = stacks_of(pieces);
  std::erase_if(stacks, [](const Stack& s) { return s.height < 2; });
  int ordered = 0;
  for (const Stack& s : stacks) {
    int points = 0;
    for (const Piece* p : s.pieces) points += rules::kStackLevelPoints * (p->level + 1);
    j.lines.push_back({"stack on block " + std::to_string(s.bottom().id) + ", " +
                           std::to_string(s.height) + " high (block n worth 10 n)",
                       static_cast<int>(s.pieces.size()), points, bottom_to_top(s)});
    ordered += rainbow_from_red(s) ? 1 : 0;
  }
  if (stacks.empty()) j.lines.push_back({"stacks of two or more", 0, 0, "none"});
  j.lines.push_back({"stacks in rainbow order from red at the bottom (one kind each)", ordered,
                     rules::kOrderedStack * ordered, ""});
  int shapes = 0;
  for (const Piece& p : pieces) shapes += stackable_shape(p) ? 1 : 0;
  j.full = group_full(static_cast<int>(cubes_of(pieces, BlockSize::kLarge).size())) +
           group_full(static_cast<int>(cubes_of(pieces, BlockSize::kSmall).size())) +
           group_full(shapes);
  if (level == 3) {
    j.lines.push_back(arches_line(pieces, stacks));
    j.full += rules::kArches;
  }
  int points = 0;
  for (const ScoreLine& l : j.lines) points += l.points;
  j.complete = points >= j.full;
  return j;
}

Judged to_the_sky(const std::vector<Piece>& pieces) {
  Judged j;
  int tallest = 0, bottom = -1;
  for (const Stack& s : stacks_of(pieces)) {
    if (s.height > tallest) {
      tallest = s.height;
      bottom = s.bottom().id;
    }
  }
  if (tallest < 2) tallest = 0;  // a block alone on the board is no stack
  const int first = std::min(tallest, rules::kSkyFirstCount);
  const int after = std::max(tallest - rules::kSkyFirstCount, 0);
  const std::string on =
      tallest > 0 ? "the stack on block " + std::to_string(bottom) : "no stack of two or more";
  j.lines.push_back({"tallest stack: its first 8 blocks", first, rules::kSkyFirst * first, on});
  j.lines.push_back({"tallest stack: blocks above the 8th", after, rules::kSkyAfter * after, ""});
  const int n = static_cast<int>(cubes_of(pieces, std::nullopt).size());
  j.full = rules::kSkyFirst * std::min(n, rules::kSkyFirstCount) +
           rules::kSkyAfter * std::max(n - rules::kSkyFirstCount, 0);
  j.complete = tallest == n;
  return j;
}

}  // namespace armlab::host::task::scoring
