// Line 'em up: one line per size at y = -0.12 m beside the arm, large at x > 0 and small at
// x < 0, in rainbow order from the arm outwards, each block straight to its colour's place.
// A block of a colour already in place (a second of that colour) goes to the first place
// past violet. Distractors are left where they are unless one stands on a place; then it is
// moved away to a free place in the far half of the board.
#include <cmath>
#include <sstream>

#include "plans.hpp"

namespace armlab::host::task {

namespace {

constexpr double kLineY = -0.12;                           // [m]
constexpr double kOnPlace = 0.012;                         // [m]
constexpr double kLargeStart = 0.08, kLargePitch = 0.048;  // [m] 6 centres in 0.24 m
constexpr double kSmallStart = -0.08, kSmallPitch = -0.040;

class LinePlan final : public ContestPlan {
 public:
  explicit LinePlan(const PlanOptions& options) : options_(options) {}

  static Eigen::Vector2d place_of(workspace::BlockSize size, int k) {
    return size == workspace::BlockSize::kLarge
               ? Eigen::Vector2d(kLargeStart + k * kLargePitch, kLineY)
               : Eigen::Vector2d(kSmallStart + k * kSmallPitch, kLineY);
  }
  static bool at(const TrackedBlock& b, const Eigen::Vector2d& p) {
    return (b.xy() - p).norm() < kOnPlace && b.level == 0;
  }
  // The block standing on place k of `size`, if any.
  static const TrackedBlock* on_place(const WorldModel& m, workspace::BlockSize size, int k) {
    const Eigen::Vector2d p = place_of(size, k);
    for (const TrackedBlock& b : m.blocks())
      if ((b.xy() - p).norm() < 0.03) return &b;
    return nullptr;
  }
  static bool in_place(const TrackedBlock& b) {
    return !b.distractor && at(b, place_of(b.size, plans::rainbow_index(b.colour)));
  }

  std::optional<Move> next(const WorldModel& model, const std::set<int>& skip) override {
    // A distractor or a wrong block on a place first.
    for (const TrackedBlock& b : model.blocks()) {
      if (skip.contains(b.id) || in_place(b)) continue;
      for (auto size : {workspace::BlockSize::kLarge, workspace::BlockSize::kSmall})
        for (int k = 0; k < 6; ++k)
          if (on_place(model, size, k) == &b) return away(model, b);
    }
    auto todo = plans::by_height_then_reach(
        model, skip, [&](const TrackedBlock& b) { return !b.distractor && !in_place(b); });
    plans::room_first(model, options_.fingers, todo);
    for (const TrackedBlock* b : todo) {
      const int k = plans::rainbow_index(b->colour);
      const Eigen::Vector2d p = place_of(b->size, k);
      if (on_place(model, b->size, k) != nullptr) continue;  // taken: it moves first
      if (auto m = plans::board_move(model, options_, *b, p,
                                     name_of(*b) + " to place " + std::to_string(k + 1) +
                                         " of the " + std::string(workspace::to_string(b->size)) +
                                         " line at " + mm_xy(p)))
        return m;
    }
    return std::nullopt;
  }

  Move away(const WorldModel& model, const TrackedBlock& b) const {
    Move m;
    m.block = b.id;
    m.pick = pick_of(b);
    for (double y = 0.30; y >= 0.12; y -= 0.045) {
      for (double x = -0.25; x <= 0.25; x += 0.05) {
        const Eigen::Vector2d p(x, y);
        if (p.norm() > 0.33 || !model.is_free(p, b.radius(), options_.clearance, b.id)) continue;
        m.place.surface = Eigen::Vector3d(x, y, 0);
        m.what = name_of(b) + " off the line to " + mm_xy(p);
        return m;
      }
    }
    m.block = -1;
    m.what = "no free place to move the " + name_of(b) + " off the line";
    return m;
  }

  bool done(const WorldModel& model) const override {
    for (const TrackedBlock& b : model.blocks())
      if (!b.distractor && !in_place(b)) return false;
    return true;
  }

  std::string progress(const WorldModel& model) const override {
    int n = 0, ok = 0;
    for (const TrackedBlock& b : model.blocks()) {
      if (b.distractor) continue;
      ++n;
      ok += in_place(b) ? 1 : 0;
    }
    std::ostringstream s;
    s << ok << " of " << n << " blocks seen are in line";
    return s.str();
  }

 private:
  PlanOptions options_;
};

}  // namespace

std::unique_ptr<ContestPlan> make_line_plan(int level, const workspace::Board& board,
                                            const PlanOptions& options) {
  (void)level;
  (void)board;
  return std::make_unique<LinePlan>(options);
}

}  // namespace armlab::host::task
