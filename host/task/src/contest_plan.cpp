// The plans' shared parts and the factory; each contest's plan is in plan_*.cpp.
#include "armlab/host/task/contest_plan.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "armlab/common/error.hpp"
#include "plans.hpp"

namespace armlab::host::task {

PickTarget pick_of(const TrackedBlock& b) {
  PickTarget t;
  t.top_centre = b.top_centre;
  t.yaw = b.yaw;
  t.size = b.edge;
  // A semicircle or an arch is held across its length (body x): its width (size / 2) is
  // under the pads' least opening.
  if (b.stackable_shape()) t.either_pair = false;
  return t;
}

std::string name_of(const TrackedBlock& b) {
  if (b.stackable_shape())
    return std::string(workspace::to_string(b.colour)) + " " +
           std::string(workspace::to_string(b.shape));
  if (b.distractor) return std::string(workspace::to_string(b.colour)) + " distractor";
  return std::string(workspace::to_string(b.colour)) + " " +
         std::string(workspace::to_string(b.size));
}

std::string mm_xy(const Eigen::Vector2d& xy) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(0);
  s << "(" << xy.x() * 1e3 << ", " << xy.y() * 1e3 << ") mm";
  return s.str();
}

std::string mm_xyz(const Eigen::Vector3d& p) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  s << "(" << p.x() * 1e3 << ", " << p.y() * 1e3 << ", " << p.z() * 1e3 << ") mm";
  return s.str();
}

std::unique_ptr<ContestPlan> make_plan(contest::Contest c, int level, const workspace::Board& board,
                                       PlanOptions options) {
  contest::check_level(c, level);
  switch (c) {
    case contest::Contest::kPickNSort:
      return make_sort_plan(level, board, options);
    case contest::Contest::kPickNStack:
      return make_tag_stack_plan(level, board, options);
    case contest::Contest::kLineEmUp:
      return make_line_plan(level, board, options);
    case contest::Contest::kStackEmHigh:
      return make_rainbow_stack_plan(level, board, options);
    case contest::Contest::kToTheSky:
      return make_sky_plan(board, options);
  }
  throw Error("make_plan: unknown contest");
}

namespace plans {

int rainbow_index(workspace::Colour c) {
  return static_cast<int>(c);
}

std::vector<const TrackedBlock*> by_height_then_reach(
    const WorldModel& model, const std::set<int>& skip,
    const std::function<bool(const TrackedBlock&)>& want) {
  std::vector<const TrackedBlock*> out;
  for (const TrackedBlock& b : model.blocks())
    if (!skip.contains(b.id) && want(b) && !model.covered(b)) out.push_back(&b);
  std::sort(out.begin(), out.end(), [](const TrackedBlock* a, const TrackedBlock* b) {
    if (a->level != b->level) return a->level > b->level;
    return a->xy().norm() < b->xy().norm();
  });
  return out;
}

bool has_room(const WorldModel& model, const FingerShape& fingers, const TrackedBlock& b) {
  const double grasp_z = b.top_centre.z() - 0.5 * b.edge;
  if (b.stackable_shape())
    return finger_collisions(model, fingers, b.xy(), b.yaw, grasp_z, b.id) == 0;
  double yaw = b.yaw;
  bool either = true;
  return choose_pair(model, fingers, b.xy(), grasp_z, b.id, yaw, either);
}

void room_first(const WorldModel& model, const FingerShape& fingers,
                std::vector<const TrackedBlock*>& blocks) {
  std::stable_partition(blocks.begin(), blocks.end(),
                        [&](const TrackedBlock* b) { return has_room(model, fingers, *b); });
}

std::optional<Move> board_move(const WorldModel& model, const PlanOptions& options,
                               const TrackedBlock& b, const Eigen::Vector2d& at, std::string what) {
  double yaw = 0;
  bool either = true;
  if (!choose_pair(model, options.fingers, at, b.edge * 0.5, b.id, yaw, either))
    return std::nullopt;
  Move m;
  m.block = b.id;
  m.pick = pick_of(b);
  m.place.surface = Eigen::Vector3d(at.x(), at.y(), 0);
  m.place.yaw = yaw;
  m.place.either_pair = either;
  m.what = std::move(what);
  return m;
}

}  // namespace plans

}  // namespace armlab::host::task
