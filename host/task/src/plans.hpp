// The contest plans' constructors and what they share (inside the task library).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "armlab/host/task/contest_plan.hpp"

namespace armlab::host::task {

[[nodiscard]] std::unique_ptr<ContestPlan> make_sort_plan(int level, const workspace::Board& board,
                                                          const PlanOptions& options);
[[nodiscard]] std::unique_ptr<ContestPlan> make_tag_stack_plan(int level,
                                                               const workspace::Board& board,
                                                               const PlanOptions& options);
[[nodiscard]] std::unique_ptr<ContestPlan> make_line_plan(int level, const workspace::Board& board,
                                                          const PlanOptions& options);
[[nodiscard]] std::unique_ptr<ContestPlan> make_rainbow_stack_plan(int level,
                                                                   const workspace::Board& board,
                                                                   const PlanOptions& options);
[[nodiscard]] std::unique_ptr<ContestPlan> make_sky_plan(const workspace::Board& board,
                                                         const PlanOptions& options);

namespace plans {

// 0 for red .. 5 for violet.
[[nodiscard]] int rainbow_index(workspace::Colour c);
// The model's blocks that `want` takes and `skip` does not name, and that have nothing on
// them (WorldModel::covered: a pick would carry the block on top along, or drop it): the
// highest first (stacks are taken apart from the top), then the nearest the arm.
[[nodiscard]] std::vector<const TrackedBlock*> by_height_then_reach(
    const WorldModel& model, const std::set<int>& skip,
    const std::function<bool(const TrackedBlock&)>& want);

// Whether the open pads have room beside `b` (finger_room.hpp): a cube on either pair of
// faces, a semicircle or an arch at its ends.
[[nodiscard]] bool has_room(const WorldModel& model, const FingerShape& fingers,
                            const TrackedBlock& b);
// `blocks` reordered, stably: those with room for the open pads first. A pad coming down on
// a crowding neighbour pushes both and the grasp closes on nothing; taken first, an
// uncrowded neighbour leaves room.
void room_first(const WorldModel& model, const FingerShape& fingers,
                std::vector<const TrackedBlock*>& blocks);

// The move of `b` onto the board at `at`, holding a pair of faces with room for the open
// pads there; nullopt when neither pair has room. `what` describes it.
[[nodiscard]] std::optional<Move> board_move(const WorldModel& model, const PlanOptions& options,
                                             const TrackedBlock& b, const Eigen::Vector2d& at,
                                             std::string what);

}  // namespace plans

}  // namespace armlab::host::task
