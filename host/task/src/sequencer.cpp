#include "armlab/host/task/sequencer.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "armlab/common/error.hpp"
#include "armlab/host/clients/host_clock.hpp"
#include "armlab/host/task/finger_room.hpp"
#include "plans.hpp"

namespace armlab::host::task {

namespace {

std::string mm(double m) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  s << m * 1e3 << " mm";
  return s.str();
}

}  // namespace

Sequencer::Sequencer(Cell& cell, WorldModel& model, ContestPlan& plan, RunOptions options,
                     Listener listener)
    : cell_(cell), model_(model), plan_(plan), options_(options), listener_(std::move(listener)) {}

void Sequencer::say(const std::string& kind, const std::string& text) {
  if (!listener_) return;
  Event e;
  e.time = clock::now() - start_;
  e.kind = kind;
  e.text = text;
  listener_(e);
}

void Sequencer::look() {
  // An interrupted move to the look pose is tried again for as long as the run's
  // interruptions last (recover() counts them).
  std::vector<vision::DetectedBlock> seen;
  for (;;) {
    try {
      seen = cell_.look();
      break;
    } catch (const std::exception& e) {
      if (!recover(e)) throw;
    }
  }
  // More than a few pixels: the camera (or the board) moved since the calibration. The
  // blocks are then seen from the tags again, before the model takes them.
  constexpr double kMovedPx = 2.0;
  if (cell_.last_tags() > 0 && cell_.last_tag_rms_px() > kMovedPx) {
    std::ostringstream d;
    d.precision(2);
    d << "the board's tags are " << cell_.last_tag_rms_px()
      << " px RMS from where the calibration puts them: has the camera moved?";
    say("drift", d.str());
    std::string why;
    if (cell_.recalibrate(why)) {
      seen = cell_.look_here();
      std::ostringstream r;
      r.precision(2);
      r << "the camera calibrated again from " << cell_.calibration().tags_used.size()
        << " tags: " << cell_.calibration().reprojection_rms << " px RMS; now "
        << cell_.last_tag_rms_px() << " px from them";
      say("recalibrated", r.str());
    } else {
      say("drift", "not calibrated again: " + why);
    }
  }
  model_.update(seen);
  int cubes = 0;
  for (const auto& b : seen) cubes += b.distractor ? 0 : 1;
  std::ostringstream s;
  s << cubes << " blocks";
  if (seen.size() > static_cast<std::size_t>(cubes))
    s << " and " << seen.size() - cubes << " distractors";
  s << " seen; " << plan_.progress(model_);
  say("look", s.str());
  double tallest = 0;
  const std::optional<Eigen::Vector2d> passed = plan_.passed_by();
  for (const TrackedBlock& b : model_.blocks()) {
    if (passed && (b.xy() - *passed).norm() < 0.03) continue;  // the tower: passed by
    tallest = std::max(tallest, b.top_centre.z());
  }
  cell_.set_tallest(tallest);
  check_landing();
}

void Sequencer::check_landing() {
  if (!placed_) return;
  const Move m = *placed_;
  placed_.reset();
  const Eigen::Vector3d want =
      m.place.surface + Eigen::Vector3d(0, 0, m.pick.size);  // the top face's centre
  double best = 1e9;
  const TrackedBlock* found = nullptr;
  for (const TrackedBlock& b : model_.blocks()) {
    if (std::abs(b.edge - m.pick.size) > 1e-3) continue;
    const double d = (b.top_centre - want).norm();
    if (d < best) best = d, found = &b;
  }
  if (found != nullptr && best <= options_.landing_tolerance) {
    say("landed", "landed " + mm(best) + " from where it was placed");
    return;
  }
  ++report_.off_target;
  say("off-target", found ? "the nearest block of its size is " + mm(best) +
                                " from the place: re-planning from the board as it is"
                          : "not seen near the place: re-planning from the board as it is");
}

bool Sequencer::recover(const std::exception& e) {
  if (options_.stop_requested && options_.stop_requested())
    throw Error(std::string("stopped by the operator (") + e.what() + ")");
  const std::optional<std::string> fault = cell_.clear_fault();
  const bool aborted = dynamic_cast<const MoveAborted*>(&e) != nullptr;
  if (!fault && !aborted) return false;
  cell_.wait_until_still();
  if (++report_.faults > options_.max_faults)
    throw Error("the run was interrupted " + std::to_string(report_.faults) +
                " times (last: " + e.what() + ")");
  if (fault)
    say("fault",
        "the controller was in FAULT (" + *fault + "; " + e.what() + "): cleared, resuming");
  else
    say("aborted", std::string(e.what()) + ": resuming from where the arm stopped");
  return true;
}

bool Sequencer::give_up(int block, const std::string& why) {
  skip_.insert(block);
  ++report_.given_up;
  say("give-up", why);
  return false;
}

bool Sequencer::ready_to_take(Move& m, const TrackedBlock& b) {
  // Room for the open pads beside the block: the pair of faces with it.
  const FingerShape fingers = finger_shape(cell_.config());
  const double grasp_z = b.top_centre.z() - 0.5 * b.edge;
  if (b.stackable_shape()) {
    // Held across its length only (pick_of): that pair has room or it is crowded.
    if (finger_collisions(model_, fingers, b.xy(), m.pick.yaw, grasp_z, b.id) > 0)
      say("crowded", "no room for the open pads at its ends; taking it as it stands");
  } else if (!choose_pair(model_, fingers, b.xy(), grasp_z, b.id, m.pick.yaw, m.pick.either_pair)) {
    // Missed like this before: the pads came down on a neighbour and pushed both.
    if (!clearing_ && attempts_[m.block] > 0 && clear_beside(b)) return false;
    say("crowded", "no pair of faces has room for the open pads; taking the given one");
  }
  if ((b.top_centre - (m.place.surface + Eigen::Vector3d(0, 0, b.edge))).norm() < 0.01) {
    // The plan wants it where it already is: its goal and its judgement disagree.
    return give_up(m.block, name_of(b) + ": already where the plan puts it, yet not counted done");
  }
  // A place the arm cannot reach is found before the block is taken, not with it held.
  try {
    (void)cell_.planner().place(cell_.joints(), m.place, m.pick.size);
  } catch (const Error& e) {
    return give_up(m.block, name_of(b) + ": its place cannot be reached: " + e.what());
  }
  return true;
}

std::optional<Grasp> Sequencer::take(const Move& m, const TrackedBlock& b, int n) {
  Grasp g;
  try {
    g = cell_.pick(m.pick);
  } catch (const CommandRejected& e) {
    if (!recover(e)) throw;
    cell_.open_gripper();
    return std::nullopt;
  } catch (const MoveAborted& e) {
    if (!recover(e)) throw;
    cell_.open_gripper();
    return std::nullopt;
  } catch (const Error& e) {
    if (recover(e)) {
      cell_.open_gripper();
      return std::nullopt;
    }
    give_up(m.block, name_of(b) + ": " + e.what());
    cell_.go_to_look_pose();
    return std::nullopt;
  }
  if (!g.held) {
    ++report_.misses;
    say("miss",
        "the pads closed to " + mm(g.opening) + " on a " + mm(g.expected) + " block: nothing held");
    cell_.open_gripper();
    if (n >= options_.max_attempts)
      give_up(m.block, name_of(b) + ": missed " + std::to_string(n) + " times");
    return std::nullopt;
  }
  return g;
}

bool Sequencer::put(const Move& m, const std::string& name) {
  // An interrupted place is planned again from where the arm stopped, block in hand, for
  // as long as the run's interruptions last (recover() counts them).
  for (;;) {
    try {
      cell_.place(m.place, m.pick.size);
      return true;
    } catch (const std::exception& e) {
      if (recover(e)) continue;
      const auto* planning = dynamic_cast<const Error*>(&e);
      if (planning == nullptr || dynamic_cast<const MoveAborted*>(&e) != nullptr) throw;
      // No plan from where the pick ended (the check before the pick planned it from the
      // look pose): the block goes back where it was taken, and is given up.
      give_up(m.block, name + ": its place cannot be planned with it in hand (" + e.what() +
                           "); putting it back where it was");
      PlaceTarget back;
      back.surface = m.pick.top_centre - Eigen::Vector3d(0, 0, m.pick.size);
      back.yaw = m.pick.yaw;
      back.either_pair = m.pick.either_pair;
      cell_.place(back, m.pick.size);
      return false;
    }
  }
}

bool Sequencer::attempt(Move m) {
  const TrackedBlock* b = model_.find(m.block);
  if (b == nullptr || !ready_to_take(m, *b)) return false;
  const int n = ++attempts_[m.block];
  say("move", m.what + (n > 1 ? " (attempt " + std::to_string(n) + ")" : ""));
  const std::optional<Grasp> g = take(m, *b, n);
  if (!g) return false;
  say("grasp", "holding it, pads " + mm(g->opening) + " apart");
  const std::string name = name_of(*b);
  model_.forget(m.block);  // `b` is gone with it
  if (!put(m, name)) return false;
  ++report_.moves;
  placed_ = m;
  return true;
}

bool Sequencer::clear_beside(const TrackedBlock& b) {
  const FingerShape fingers = finger_shape(cell_.config());
  const double grasp_z = b.top_centre.z() - 0.5 * b.edge;
  std::vector<int> in_way = finger_hits(model_, fingers, b.xy(), b.yaw, grasp_z, b.id);
  for (int id : finger_hits(model_, fingers, b.xy(), b.yaw + kPi / 2, grasp_z, b.id))
    in_way.push_back(id);
  PlanOptions po;
  po.fingers = fingers;
  const Eigen::Vector2d from = b.xy();
  const std::string crowded = name_of(b);
  for (const int id : in_way) {
    const TrackedBlock* n = model_.find(id);
    if (n == nullptr || n->level > 0 || skip_.contains(id) || !plans::has_room(model_, fingers, *n))
      continue;
    // The nearest free place on rings around it, off the crowded block, in its half.
    for (double r = 0.06; r < 0.25; r += 0.03) {
      for (int k = 0; k < 16; ++k) {
        const double a = k * kPi / 8;
        const Eigen::Vector2d at = n->xy() + r * Eigen::Vector2d(std::cos(a), std::sin(a));
        if ((at - from).norm() < 0.06 || (at.y() > 0) != (n->xy().y() > 0)) continue;
        if (at.norm() < 0.12 || at.norm() > 0.33) continue;
        if (!model_.is_free(at, n->radius(), po.clearance, n->id)) continue;
        std::optional<Move> m = plans::board_move(
            model_, po, *n, at,
            name_of(*n) + " aside to " + mm_xy(at) + ", out of the way of the " + crowded);
        if (!m) continue;
        clearing_ = true;
        try {
          (void)attempt(*m);
        } catch (...) {
          clearing_ = false;
          throw;
        }
        clearing_ = false;
        return true;
      }
    }
  }
  return false;
}

RunReport Sequencer::run() {
  start_ = clock::now();
  const auto elapsed = [&] { return clock::now() - start_; };
  look();
  for (int k = 0; k < options_.max_moves; ++k) {
    if (options_.stop_requested && options_.stop_requested()) {
      report_.why = "stopped by the operator";
      break;
    }
    if (plan_.done(model_)) {
      report_.goal_met = true;
      report_.why = "the goal holds: " + plan_.progress(model_);
      break;
    }
    if (elapsed() > options_.time_budget) {
      report_.out_of_time = true;
      report_.why = "out of time after " + std::to_string(static_cast<int>(elapsed())) + " s";
      break;
    }
    // A move that cannot end inside the budget is not begun: the run would end over time
    // with it (a place takes about as long as the ones before it).
    const double typical = timed_moves_ > 0 ? move_seconds_ / timed_moves_ : 0.0;
    if (elapsed() + typical > options_.time_budget) {
      report_.out_of_time = true;
      std::ostringstream w;
      w.precision(3);
      w << "out of time: " << options_.time_budget - elapsed() << " s left, and a move takes about "
        << typical << " s";
      report_.why = w.str();
      break;
    }
    const std::optional<Move> m = plan_.next(model_, skip_);
    if (!m) {
      report_.why = "nothing more can be done: " + plan_.progress(model_);
      break;
    }
    if (m->block < 0) {
      report_.why = m->what;
      break;
    }
    const double began = elapsed();
    const bool placed = attempt(*m);
    look();
    if (placed) {
      ++timed_moves_;
      move_seconds_ += elapsed() - began;
    }
  }
  report_.elapsed = elapsed();
  say(report_.goal_met ? "done" : "stopped", report_.why);
  return report_;
}

std::string to_json(contest::Contest contest, int level, const RunReport& r) {
  return nlohmann::json{{"contest", std::string(contest::to_string(contest))},
                        {"level", level},
                        {"goal_met", r.goal_met},
                        {"out_of_time", r.out_of_time},
                        {"elapsed_s", r.elapsed},
                        {"moves", r.moves},
                        {"misses", r.misses},
                        {"off_target", r.off_target},
                        {"given_up", r.given_up},
                        {"faults", r.faults},
                        {"why", r.why}}
      .dump();
}

}  // namespace armlab::host::task
