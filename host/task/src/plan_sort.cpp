// Pick 'n sort: every block into the -y half, small ones at x < 0 and large at x > 0.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "plans.hpp"

namespace armlab::host::task {

namespace {

constexpr double kZoneMargin = 0.004;  // [m] a sorted block's footprint inside its side

class SortPlan final : public ContestPlan {
 public:
  SortPlan(const workspace::Board& board, const PlanOptions& options) : options_(options) {
    (void)board;
    // Candidate places every 10 mm over the side's part of the -y half, the nearest the
    // arm first; the first free one with room for the open pads is taken, so the blocks
    // pack as close to the arm as the pads allow.
    for (double y = -0.02; y >= -0.175; y -= 0.01)
      for (double x = 0.07; x <= 0.34; x += 0.01)
        if (const double r = std::hypot(x, y); r >= 0.11 && r <= 0.33) places_.emplace_back(x, y);
    std::sort(places_.begin(), places_.end(),
              [](const auto& a, const auto& b) { return a.norm() < b.norm(); });
  }

  static constexpr double kTightClearance = 0.002;  // [m]

  bool sorted(const TrackedBlock& b) const {
    if (b.distractor) return true;
    const bool large = b.size == workspace::BlockSize::kLarge;
    return b.top_centre.y() + b.radius() < kZoneMargin / 2 &&
           (large ? b.xy().x() > 0.0 : b.xy().x() < 0.0);
  }

  std::optional<Move> next(const WorldModel& model, const std::set<int>& skip) override {
    auto todo =
        plans::by_height_then_reach(model, skip, [&](const TrackedBlock& b) { return !sorted(b); });
    plans::room_first(model, options_.fingers, todo);
    // The usual clearance first; a side full at that packs closer, as squares (nine large
    // blocks of level 3 need it), the pads' room still checked at each place.
    for (const double clearance : {options_.clearance, kTightClearance}) {
      for (const TrackedBlock* b : todo) {
        const double side = b->size == workspace::BlockSize::kLarge ? 1.0 : -1.0;
        for (const Eigen::Vector2d& p : places_) {
          const Eigen::Vector2d at(side * p.x(), p.y());
          if (at.y() + b->radius() + kZoneMargin > 0) continue;  // wholly in the -y half
          // Packed closer, as the square it lands as (board_move turns it square to the
          // board's axes, or a quarter turn off).
          const bool free = clearance == kTightClearance
                                ? model.is_free_square(at, b->edge / 2, 0.0, clearance, b->id)
                                : model.is_free(at, b->radius(), clearance, b->id);
          if (!free) continue;
          if (auto m = plans::board_move(model, options_, *b, at,
                                         name_of(*b) + " to the " + (side > 0 ? "large" : "small") +
                                             " side at " + mm_xy(at)))
            return m;
        }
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
