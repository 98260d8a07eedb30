// Pick 'n sort: every block into the -y half, small ones at x < 0 and large at x > 0.
#include <cmath>
#include <sstream>

#include "plans.hpp"

namespace armlab::host::task {

namespace {

class SortPlan final : public ContestPlan {
 public:
  SortPlan(const workspace::Board& board, const PlanOptions& options) : options_(options) {
    (void)board;
    // Places on a grid beside the arm, nearest first: rows 75 mm apart (the pads close
    // across the arm's reach, about along y here), columns 55 mm apart.
    for (double y : {-0.085, -0.155})
      for (double x = 0.09; x <= 0.32; x += 0.055) places_.emplace_back(x, y);
  }

  bool sorted(const TrackedBlock& b) const {
    if (b.distractor) return true;
    const bool large = b.size == workspace::BlockSize::kLarge;
    return b.top_centre.y() + b.radius() < 0 && (large ? b.xy().x() > 0.0 : b.xy().x() < 0.0);
  }

  std::optional<Move> next(const WorldModel& model, const std::set<int>& skip) override {
    const auto todo =
        plans::by_height_then_reach(model, skip, [&](const TrackedBlock& b) { return !sorted(b); });
    for (const TrackedBlock* b : todo) {
      const double side = b->size == workspace::BlockSize::kLarge ? 1.0 : -1.0;
      for (const Eigen::Vector2d& p : places_) {
        const Eigen::Vector2d at(side * p.x(), p.y());
        if (!model.is_free(at, b->radius(), options_.clearance, b->id)) continue;
        double yaw = 0;
        bool either = true;
        if (!choose_pair(model, options_.fingers, at, b->edge * 0.5, b->id, yaw, either)) continue;
        Move m;
        m.block = b->id;
        m.pick = pick_of(*b);
        m.place.surface = Eigen::Vector3d(at.x(), at.y(), 0);
        m.place.yaw = yaw;
        m.place.either_pair = either;
        m.what =
            name_of(*b) + " to the " + (side > 0 ? "large" : "small") + " side at " + mm_xy(at);
        return m;
      }
    }
    return std::nullopt;
  }

  bool done(const WorldModel& model) const override {
    for (const TrackedBlock& b : model.blocks())
      if (!sorted(b)) return false;
    return true;
  }

  std::string progress(const WorldModel& model) const override {
    int cubes = 0, ok = 0;
    for (const TrackedBlock& b : model.blocks()) {
      if (b.distractor) continue;
      ++cubes;
      if (sorted(b)) ++ok;
    }
    std::ostringstream s;
    s << ok << " of " << cubes << " blocks seen are sorted";
    return s.str();
  }

 private:
  PlanOptions options_;
  std::vector<Eigen::Vector2d> places_;
};

}  // namespace

std::unique_ptr<ContestPlan> make_sort_plan(int level, const workspace::Board& board,
                                            const PlanOptions& options) {
  (void)level;  // the same goal at every level; L3's stacks are taken from the top
  return std::make_unique<SortPlan>(board, options);
}

}  // namespace armlab::host::task
