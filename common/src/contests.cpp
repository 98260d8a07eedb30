#include "armlab/common/contests.hpp"

#include "armlab/common/error.hpp"

namespace armlab::contest {

std::string_view to_string(Contest c) noexcept {
  switch (c) {
    case Contest::kPickNSort:
      return "pick-n-sort";
    case Contest::kPickNStack:
      return "pick-n-stack";
    case Contest::kLineEmUp:
      return "line-em-up";
    case Contest::kStackEmHigh:
      return "stack-em-high";
    case Contest::kToTheSky:
      return "to-the-sky";
  }
  return "?";
}

std::optional<Contest> contest_from_string(std::string_view s) noexcept {
  for (Contest c : kContests)
    if (to_string(c) == s) return c;
  return std::nullopt;
}

std::string contest_names() {
  std::string out;
  for (Contest c : kContests) {
    if (!out.empty()) out += ", ";
    out += to_string(c);
  }
  return out;
}

Contest parse_contest(std::string_view s) {
  if (const auto c = contest_from_string(s)) return *c;
  throw Error("unknown contest '" + std::string(s) + "' (known: " + contest_names() + ")");
}

int level_count(Contest c) noexcept {
  return c == Contest::kToTheSky ? 1 : 3;
}

void check_level(Contest c, int level) {
  if (level >= 1 && level <= level_count(c)) return;
  throw Error("contest " + std::string(to_string(c)) + " has no level " + std::to_string(level) +
              " (levels 1.." + std::to_string(level_count(c)) + ")");
}

double time_limit(Contest c) noexcept {
  switch (c) {
    case Contest::kPickNSort:
      return 180;
    case Contest::kPickNStack:
      return 120;
    case Contest::kLineEmUp:
    case Contest::kStackEmHigh:
    case Contest::kToTheSky:
      return 600;
  }
  return 0;
}

}  // namespace armlab::contest
