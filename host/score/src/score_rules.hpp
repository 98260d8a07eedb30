// One function per contest's rules over the pieces (docs/contests.md). Private to
// host/score/src/score*.cpp.
#pragma once

#include <string>
#include <vector>

#include "armlab/host/score/score.hpp"
#include "score_pieces.hpp"

namespace armlab::host::task::scoring {

// What a contest's rules make of the pieces.
struct Judged {
  std::vector<ScoreLine> lines;
  int full = 0;              // the most the lines can earn on this board
  bool complete = false;     // every block where the rules want it (the bonus needs it)
  bool rule_broken = false;  // a rule that withholds the bonus (pick 'n stack's tool box)
  std::string broken;        // which
};

[[nodiscard]] Judged line_em_up(const std::vector<Piece>& pieces, int level);
[[nodiscard]] Judged stack_em_high(const std::vector<Piece>& pieces, int level);
[[nodiscard]] Judged to_the_sky(const std::vector<Piece>& pieces);

// The cubes among the pieces, of one size class or all.
[[nodiscard]] std::vector<const Piece*> cubes_of(const std::vector<Piece>& pieces,
                                                 std::optional<workspace::BlockSize> size);

}  // namespace armlab::host::task::scoring
