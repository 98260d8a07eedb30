// The stacking contests: pick 'n stack (two stacks of three on the tags beside the arm, larger
// blocks lower), stack 'em high (one stack per size in rainbow order, red at the bottom) and
// to the sky (one stack, as high as the arm places).
//
// A stack's state is read from the model each time: the block seen on top of its site, its
// level (how many lie under it) and its top's height; a place goes on that measured top.
// A site whose top breaks the site's rule (a wrong colour) is taken down to where it went
// wrong. A block the next place needs but that lies hidden under others is uncovered first:
// the blocks on it are moved aside to free places near where they stand.
#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>

#include "plans.hpp"

namespace armlab::host::task {

namespace {

struct Site {
  std::string name;
  Eigen::Vector2d xy;
  int capacity = 3;
  bool level_pads = false;  // places on it keep the pads level (PlaceTarget), the yaw free
  // Whether `b` may go at `position` (0 = bottom) on a stack whose top is `top` (or none).
  std::function<bool(const TrackedBlock& b, int position, const TrackedBlock* top)> accepts;
};

constexpr double kOnSite = 0.015;  // [m] a block this near a site's centre stands on it
// [m] a block this near a tower's axis is beside it: the open gripper (60 mm across) and the
// fingers coming down over it pass the tower's side.
constexpr double kBesideTower = 0.075;
constexpr int kShortTower = 3;  // blocks: a tower this short stays under the pick's approach

class StackPlan final : public ContestPlan {
 public:
  StackPlan(std::vector<Site> sites, std::function<bool(const TrackedBlock&)> wanted,
            const PlanOptions& options)
      : sites_(std::move(sites)), wanted_(std::move(wanted)), options_(options) {}

  // The block on top of site s, or none.
  const TrackedBlock* top_of(const WorldModel& model, const Site& s) const {
    const TrackedBlock* top = nullptr;
    for (const TrackedBlock& b : model.blocks())
      if ((b.xy() - s.xy).norm() < kOnSite + b.edge * 0.2 &&
          (top == nullptr || b.top_centre.z() > top->top_centre.z()))
        top = &b;
    return top;
  }
  static int count_of(const TrackedBlock* top) { return top ? top->level + 1 : 0; }

  bool on_a_site(const WorldModel& model, const TrackedBlock& b) const {
    for (const Site& s : sites_)
      if (top_of(model, s) == &b) return true;
    return false;
  }

  std::optional<Move> next(const WorldModel& model, const std::set<int>& skip) override {
    // A site whose top is wrong: take it off (aside).
    for (const Site& s : sites_) {
      const TrackedBlock* top = top_of(model, s);
      if (top == nullptr || skip.contains(top->id)) continue;
      if (!s.accepts(*top, top->level, nullptr))
        return aside(model, *top, "off " + s.name + " (out of order)");
    }
    // The next block for the fullest site that is not full.
    const auto candidates = plans::by_height_then_reach(
        model, skip, [&](const TrackedBlock& b) { return wanted_(b) && !on_a_site(model, b); });
    // The largest that fits first: a stack's base takes the large blocks; of those alike, one
    // with room for the open pads beside it before one crowded by a neighbour (a pad coming
    // down on the neighbour pushes both, and the grasp closes on nothing).
    auto largest = candidates;
    plans::room_first(model, options_.fingers, largest);
    // Beside a tower the gripper comes down past it: a block there is taken while the tower
    // is short, else last (its pick would sweep the gripper through the tower).
    for (const Site& s : sites_) {
      if (!s.level_pads) continue;
      const bool short_tower = count_of(top_of(model, s)) < kShortTower;
      std::stable_partition(largest.begin(), largest.end(), [&](const TrackedBlock* b) {
        return ((b->xy() - s.xy).norm() < kBesideTower) == short_tower;
      });
    }
    std::stable_sort(
        largest.begin(), largest.end(),
        [](const TrackedBlock* a, const TrackedBlock* b) { return a->edge > b->edge; });
    for (const Site& s : sites_) {
      const TrackedBlock* top = top_of(model, s);
      const int n = count_of(top);
      if (n >= s.capacity) continue;
      for (const TrackedBlock* b : largest) {
        if (!s.accepts(*b, n, top)) continue;
        return onto(model, *b, s, top);
      }
    }
    // Nothing fits: uncover a hidden block by moving a covering one aside.
    if (!done(model)) {
      for (const TrackedBlock* b : candidates)
        if (b->level > 0) return aside(model, *b, "aside (uncovering what lies under it)");
    }
    return std::nullopt;
  }

  Move onto(const WorldModel& model, const TrackedBlock& b, const Site& s,
            const TrackedBlock* top) const {
    (void)model;
    Move m;
    m.block = b.id;
    m.pick = pick_of(b);
    const double z = top ? top->top_centre.z() : 0.0;
    Eigen::Vector2d xy = top ? top->xy() : s.xy;  // on the top as it stands
    if (top && s.level_pads) {
      // The tower: on its axis, where its reach was worked out and where each place undoes
      // the lean of the ones before, when the top stands near it (a cube set 6 mm off the
      // one under it still has its centre of mass well over it).
      constexpr double kToAxis = 0.006;  // [m]
      const Eigen::Vector2d off = s.xy - top->xy();
      xy += off.norm() <= kToAxis ? off : off.normalized() * kToAxis;
    }
    m.place.surface = Eigen::Vector3d(xy.x(), xy.y(), z);
    m.place.yaw = top ? top->yaw : 0.0;
    // A semicircle or an arch turned onto the one under it, its curve the same way (held at
    // its yaw: pick_of).
    if (b.stackable_shape()) m.place.either_pair = false;
    m.place.level_pads = s.level_pads;
    const auto n = static_cast<std::size_t>(count_of(top));
    if (s.level_pads && n < options_.tower_pitches.size())
      m.place.pitch = options_.tower_pitches[n];
    if (s.level_pads && top) {
      KeepOut k;  // the tower under the place, as wide as its top at any yaw
      k.xy = top->xy();
      k.half = 0.5 * std::sqrt(2.0) * top->edge;
      k.top = z;
      m.place.keep_out = k;
    }
    if (m.place.pitch && *m.place.pitch < kPi / 2 - 1e-9)
      m.place.back_out = options_.tower_back_out;
    std::ostringstream w;
    w << name_of(b) << " onto " << s.name << " as block " << count_of(top) + 1;
    m.what = w.str();
    return m;
  }

  Move aside(const WorldModel& model, const TrackedBlock& b, const std::string& why) const {
    Move m;
    m.block = b.id;
    m.pick = pick_of(b);
    // The nearest free board place on rings around where it stands, away from the sites.
    for (double r = 0.06; r < 0.3; r += 0.03) {
      for (int k = 0; k < 16; ++k) {
        const double a = k * kPi / 8;
        const Eigen::Vector2d at = b.xy() + r * Eigen::Vector2d(std::cos(a), std::sin(a));
        if (at.y() < 0.05 || at.norm() > 0.33 || at.norm() < 0.12) continue;
        bool near_site = false;
        for (const Site& s : sites_) near_site |= (at - s.xy).norm() < 0.07;
        if (near_site || !model.is_free(at, b.radius(), options_.clearance, b.id)) continue;
        if (auto placed = plans::board_move(model, options_, b, at,
                                            name_of(b) + " " + why + " to " + mm_xy(at)))
          return *placed;
      }
    }
    m.block = -1;
    m.what = "no free place to put the " + name_of(b) + " aside";
    return m;
  }

  bool done(const WorldModel& model) const override {
    for (const Site& s : sites_) {
      const TrackedBlock* top = top_of(model, s);
      if (count_of(top) < s.capacity || !s.accepts(*top, top->level, nullptr)) return false;
    }
    return true;
  }

  std::optional<Eigen::Vector2d> passed_by() const override {
    for (const Site& s : sites_)
      if (s.level_pads) return s.xy;
    return std::nullopt;
  }

  std::string progress(const WorldModel& model) const override {
    std::ostringstream out;
    for (const Site& s : sites_) {
      if (out.tellp() > 0) out << ", ";
      out << s.name << " " << count_of(top_of(model, s)) << "/" << s.capacity;
    }
    return out.str();
  }

 private:
  std::vector<Site> sites_;
  std::function<bool(const TrackedBlock&)> wanted_;
  PlanOptions options_;
};

bool is_cube(const TrackedBlock& b) {
  return !b.distractor;
}

// Larger lower: a block no larger than the top it goes on.
bool size_rule(const TrackedBlock& b, int position, const TrackedBlock* top) {
  (void)position;
  return !b.distractor && (top == nullptr || b.edge <= top->edge + 1e-3);
}

Site rainbow_site(std::string name, Eigen::Vector2d xy, workspace::BlockSize size) {
  Site s;
  s.name = std::move(name);
  s.xy = xy;
  s.capacity = 6;
  s.accepts = [size](const TrackedBlock& b, int position, const TrackedBlock*) {
    return !b.distractor && b.size == size && plans::rainbow_index(b.colour) == position;
  };
  return s;
}

// Stack 'em high level 3: the semicircles and arches in a stack of their own, rainbow order.
Site shapes_site(Eigen::Vector2d xy) {
  Site s;
  s.name = "the arches";
  s.xy = xy;
  s.capacity = 6;
  s.accepts = [](const TrackedBlock& b, int position, const TrackedBlock*) {
    return b.stackable_shape() && plans::rainbow_index(b.colour) == position;
  };
  return s;
}

}  // namespace

std::unique_ptr<ContestPlan> make_tag_stack_plan(int level, const workspace::Board& board,
                                                 const PlanOptions& options) {
  (void)level;
  std::vector<Site> sites;
  for (const workspace::BoardTag& t : board.tags) {
    if (t.centre.y() > 0.1) continue;  // the tags beside the arm: nearer, and clear of the start
    Site s;
    s.name = "tag " + std::to_string(t.id);
    s.xy = t.centre;
    s.capacity = 3;
    s.accepts = size_rule;
    sites.push_back(s);
  }
  return std::make_unique<StackPlan>(std::move(sites), is_cube, options);
}

std::unique_ptr<ContestPlan> make_rainbow_stack_plan(int level, const workspace::Board& board,
                                                     const PlanOptions& options) {
  (void)board;
  std::vector<Site> sites;
  // Beside the arm in the -y half, where both reach their top straight down.
  sites.push_back(rainbow_site("the large stack", {0.15, -0.11}, workspace::BlockSize::kLarge));
  if (level >= 2)
    sites.push_back(rainbow_site("the small stack", {-0.15, -0.11}, workspace::BlockSize::kSmall));
  if (level < 3) return std::make_unique<StackPlan>(std::move(sites), is_cube, options);
  // L3: the small stack, and the semicircles and arches where the large stack would stand.
  sites.front() = shapes_site(sites.front().xy);
  std::swap(sites.front(), sites.back());
  return std::make_unique<StackPlan>(
      std::move(sites), [](const TrackedBlock& b) { return is_cube(b) || b.stackable_shape(); },
      options);
}

std::unique_ptr<ContestPlan> make_sky_plan(const workspace::Board& board,
                                           const PlanOptions& options) {
  (void)board;
  Site s;
  s.name = "the tower";
  s.xy = options.tower;
  s.capacity = options.blocks > 0 ? options.blocks : 40;
  s.accepts = size_rule;
  // Its high places are tilted toward the side: a rolled wrist would swing a finger down
  // through the tower's top as the pads open.
  s.level_pads = true;
  std::vector<Site> sites{s};
  return std::make_unique<StackPlan>(std::move(sites), is_cube, options);
}

}  // namespace armlab::host::task
