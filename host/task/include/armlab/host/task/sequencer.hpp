// Runs a contest plan on the cell: look -> choose -> pick -> check the grasp -> place ->
// look again -> check the landing, until the plan's goal holds, nothing more can be done,
// or the time budget is spent. Every step is reported as an event as it happens.
//
// Recovery
// - A grasp that holds nothing (the pads closed past the block's width): the gripper opens
//   where it is, the board is looked at again (the block may have been pushed) and the plan
//   chooses again; a block missed max_attempts times is given up, with the reason. A block
//   missed with neighbours in the way of both pairs of pads is not tried the same way again:
//   a neighbour in the way (one on the board with room for its own pick) is first moved
//   aside, at least 60 mm off, in its half of the board.
// - A pick or place that cannot be planned (out of reach, no straight line): the block is
//   given up at once, with the planner's reason.
// - A block that did not land where it was placed (re-detected more than landing_tolerance
//   away, or not at all), a topple, a knock: nothing special; the next look shows the
//   board as it is and the plan chooses from that.
// - The controller in FAULT (a servo that stopped answering for a while), or a move it
//   aborted (its watchdog missed this client's heartbeats, a joint fell behind): the fault
//   is cleared once the servos answer again, at most max_faults interruptions in a run, and
//   the move resumes: a held block is placed as planned, else the board is looked at again.
// - Any other refusal: the run stops with the reason (the arm holds).
#pragma once

#include <chrono>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>

#include "armlab/host/task/cell.hpp"
#include "armlab/host/task/contest_plan.hpp"
#include "armlab/host/task/world_model.hpp"

namespace armlab::host::task {

struct Event {
  double time = 0;   // [s] since the run started
  std::string kind;  // look, move, grasp, miss, place, landed, off-target, give-up, done, ...
  std::string text;  // what happened, in words
};

struct RunOptions {
  double time_budget = 180;          // [s]
  int max_attempts = 3;              // grasps of one block before it is given up
  double landing_tolerance = 0.010;  // [m] re-detected this near the place: landed
  int max_moves = 200;               // a bound on the run, whatever the plan says
  int max_faults = 8;                // interruptions (faults, aborted moves) recovered
  // Asked between the run's steps and before it recovers from an interruption: true ends
  // the run there ("stopped by the operator"), an interrupted move not resumed (an
  // emergency stop pressed at the station). Empty: never.
  std::function<bool()> stop_requested;
};

struct RunReport {
  bool goal_met = false;
  bool out_of_time = false;
  double elapsed = 0;  // [s]
  int moves = 0;       // blocks placed
  int misses = 0;      // grasps that held nothing
  int off_target = 0;  // places re-detected away from where they were meant
  int given_up = 0;
  int faults = 0;   // interruptions recovered (faults cleared, aborted moves resumed)
  std::string why;  // why the run ended
};

// The report as a JSON object's text: {contest, level, goal_met, out_of_time, elapsed_s,
// moves, misses, off_target, given_up, faults, why}.
[[nodiscard]] std::string to_json(contest::Contest contest, int level, const RunReport& report);

class Sequencer {
 public:
  using Listener = std::function<void(const Event&)>;
  Sequencer(Cell& cell, WorldModel& model, ContestPlan& plan, RunOptions options,
            Listener listener = {});

  RunReport run();

 private:
  void say(const std::string& kind, const std::string& text);
  void look();
  // One move: true when the block was placed.
  bool attempt(Move move);
  // attempt()'s steps. Before the pick: chooses the pair of faces with room for the pads
  // (written into move.pick); false when the move is not to be made now (a neighbour was
  // moved aside instead, or the block was given up: already where the plan puts it, or its
  // place out of reach).
  bool ready_to_take(Move& move, const TrackedBlock& b);
  // The pick of attempt number `n` and its recovery: the grasp when it holds the block, none
  // when it does not (the gripper opened again, or the block given up).
  std::optional<Grasp> take(const Move& move, const TrackedBlock& b, int n);
  // The place, the block in hand and named `name`, with its recovery: true when placed,
  // false when it was put back where it was taken and given up.
  bool put(const Move& move, const std::string& name);
  // Skips `block` for the rest of the run and says why; false, for attempt()'s return.
  bool give_up(int block, const std::string& why);
  // Moves aside a neighbour in the way of the open pads over `b` (either pair); true when one
  // was taken (placed or not: the board is to be looked at again).
  bool clear_beside(const TrackedBlock& b);
  void check_landing();
  // After a step threw: clears a controller FAULT (true), or rethrows.
  bool recover(const std::exception& e);

  Cell& cell_;
  WorldModel& model_;
  ContestPlan& plan_;
  RunOptions options_;
  Listener listener_;
  double start_ = 0;  // [s] on the host's clock (host_clock.hpp: simulated in lockstep)
  std::set<int> skip_;
  std::map<int, int> attempts_;
  bool clearing_ = false;  // inside clear_beside's move
  RunReport report_;
  // The last place, checked at the next look.
  std::optional<Move> placed_;
  // Moves that placed their block, and the time they took with the look after [s].
  int timed_moves_ = 0;
  double move_seconds_ = 0;
};

}  // namespace armlab::host::task
