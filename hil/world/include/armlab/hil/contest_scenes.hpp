// Each contest's and level's starting board (../../../../docs/contests.md), seeded: the same
// contest, level, seed and count make the same blocks on every run.
//
// Every block starts where the arm can pick it straight down: its centre in
// contest::kStartRegion (and, for pick 'n stack, inside the tool box less kToolBoxMargin),
// clear of the tags and the base plate, yaw random, never overlapping another. Pre-stacks
// are cubes on cubes of the same size or larger.
#pragma once

#include <cstdint>
#include <vector>

#include "armlab/common/contests.hpp"
#include "armlab/hil/scene.hpp"

namespace armlab::hil {

inline constexpr int kSkyDefaultBlocks = 24;  // small cubes in a to-the-sky scene
// The most cubes a to-the-sky scene may ask for: under the 48 small cubes the region held
// for each seed the contest scenes' tests try (1..20), so that a count within it does not
// fail for want of room.
inline constexpr int kMaxSkyBlocks = 40;
// [m] pick 'n stack's blocks start this far inside the tool box, so that the tool above a
// block's centre keeps to the box.
inline constexpr double kToolBoxMargin = 0.02;

// The blocks of `contest` at `level` (contest::check_level) from `seed`. `blocks` is the
// cube count of a to-the-sky scene, 1..kMaxSkyBlocks (0: kSkyDefaultBlocks); the other
// contests have a fixed set and refuse a count other than 0. Throws armlab::Error naming the
// value and the rule.
[[nodiscard]] std::vector<Block> contest_scene(const Board& board, contest::Contest contest,
                                               int level, std::uint64_t seed, int blocks = 0);

// The spec contest_scene places (objects listed, region confined) before any retry; for
// tools and tests that want to see the rules.
[[nodiscard]] SceneSpec contest_spec(const Board& board, contest::Contest contest, int level,
                                     std::uint64_t seed, int blocks = 0);

}  // namespace armlab::hil
