// The course's tasks and contests as every program names them (the rules, and how the
// project reads them: docs/contests.md): the twin generates each contest's starting board, the host plans, runs and
// scores them. Only the vocabulary and the fixed figures live here; the twin's scene
// generator and the host's scoring apply them.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace armlab::contest {

enum class Contest : std::uint8_t { kPickNSort, kPickNStack, kLineEmUp, kStackEmHigh, kToTheSky };
inline constexpr std::array<Contest, 5> kContests{Contest::kPickNSort, Contest::kPickNStack,
                                                  Contest::kLineEmUp, Contest::kStackEmHigh,
                                                  Contest::kToTheSky};

// "pick-n-sort", "pick-n-stack", "line-em-up", "stack-em-high", "to-the-sky".
[[nodiscard]] std::string_view to_string(Contest c) noexcept;
[[nodiscard]] std::optional<Contest> contest_from_string(std::string_view s) noexcept;
// The names above joined by ", " (for error messages and help).
[[nodiscard]] std::string contest_names();
// Throws armlab::Error naming the value and the known names.
[[nodiscard]] Contest parse_contest(std::string_view s);

// Levels 1..level_count (to the sky has one).
[[nodiscard]] int level_count(Contest c) noexcept;
// Throws armlab::Error naming the contest, the level and the range.
void check_level(Contest c, int level);

// [s] the contest's time limit.
[[nodiscard]] double time_limit(Contest c) noexcept;

}  // namespace armlab::contest
