// The bus budget: what this cycle reads and writes, within its period. A cycle makes one
// state read, one goal write, and at most one more exchange (the extra: a step of a bus
// procedure, a Hardware Error Status read, or a health read), only when what is left of
// the period holds it. Every exchange is over by the cycle's bus end: the loop's next
// wake-up less kPeriodMargin of the period. Where the period cannot hold everything:
// an unchanged goal write gives way to the extra; so does a changed one once the extra has
// waited kMaxExtraWait (the servos then hold the previous goal a cycle), and where even the
// read and the extra do not fit together, the overdue extra takes the read's place once.
//
// Its decisions are small and made every cycle: defined here, so that they inline.
//
// Owns: this cycle's bus end, the time the bus is busy until, how long the extra has
// waited, and the counters (extras made, deferred, reads given way). Inputs: the wire
// times of each exchange (BusMaster::wire_times()), the loop's deadline, the steady clock's
// readings the caller passes, the trajectory clock's `now`. Outputs: decisions (which extra,
// whether it fits, the goal write's mode, the state read's deadline). Never touches the bus
// and never reads a clock itself, so it is tested with plain time points.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>

#include "armlab/controller/bus_master.hpp"

namespace armlab::controller {

// The cycle's one extra exchange.
enum class Extra : std::uint8_t { kNone, kProcedure, kHardwareError, kHealth };
// Whether the goal write goes, or may give way to the extra exchange.
enum class GoalWrite : std::uint8_t { kAlways, kUnlessUnchanged, kGiveWay };

class BusBudget {
 public:
  using Clock = std::chrono::steady_clock;
  // What the adapter and the operating system add to an exchange's wire time before its
  // reply is in hand (a U2D2 in low-latency mode, or a pty): an extra is begun only when
  // this much is left after its wire time.
  static constexpr auto kTurnaround = std::chrono::microseconds(150);
  static constexpr double kPeriodMargin = 0.05;  // share of the period the bus work ends before
  static constexpr double kMaxExtraWait = 0.05;  // [s] an extra exchange waits for room at most

  // `wire` must outlive the budget; `period` [s] is the loop's.
  BusBudget(const BusMaster::WireTimes& wire, double period) noexcept
      : wire_(wire), period_(period) {}

  // The extra this cycle wants, most urgent first: a procedure's step, an alert's error
  // bits, a health read.
  [[nodiscard]] static Extra choose(bool procedure, bool alert, bool health_due) noexcept {
    if (procedure) return Extra::kProcedure;
    if (alert) return Extra::kHardwareError;
    return health_due ? Extra::kHealth : Extra::kNone;
  }

  // A cycle begins: its exchanges must be over kPeriodMargin before `bus_deadline`.
  void begin(Clock::time_point bus_deadline) noexcept {
    end_ = bus_deadline - std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double>(kPeriodMargin * period_));
  }
  void set_end(Clock::time_point end) noexcept { end_ = end; }  // outside the loop
  [[nodiscard]] Clock::time_point end() const noexcept { return end_; }

  // Whether the state read gives way to `waiting` this cycle, the steady clock at `start`.
  [[nodiscard]] bool read_gives_way(Clock::time_point start, Extra waiting,
                                    Clock::time_point now) const noexcept {
    const bool holds_both =
        start + wire_.state_read + wire_.small_exchange + 2 * kTurnaround <= end_;
    return !holds_both && waiting != Extra::kNone && waited_too_long(now);
  }
  // The extra in the read's place: over in time for the goal write to follow.
  void begin_in_read_place(Clock::time_point start) noexcept;
  void end_in_read_place(Clock::time_point now) noexcept;
  // The state read's deadline: the goal write still fits after it; a cycle that began late
  // still gives the replies their wire time (it overruns rather than reading nothing).
  [[nodiscard]] Clock::time_point read_deadline(Clock::time_point start) const noexcept {
    return std::max(end_ - wire_.arm_goal_write, start + wire_.state_read + kTurnaround);
  }

  // The bus is busy until `t` (the read is over), or until the goals written at `t` are out.
  void busy_from(Clock::time_point t) noexcept { busy_until_ = t; }
  void goals_written(Clock::time_point t) noexcept { busy_until_ = t + wire_.goal_write; }
  // Whether `e` fits in what is left (`torque_write`: the procedure's step is a Sync Write
  // of Torque Enable, which has no reply to wait for).
  [[nodiscard]] bool fits(Extra e, bool torque_write) const noexcept {
    return fits_after(busy_until_, e, torque_write);
  }
  // The goal write's mode: kAlways when the extra fits after it (or there is none);
  // `must_go`: goals torque goes on over, which never give way.
  [[nodiscard]] GoalWrite goal_write(Extra e, bool torque_write, bool must_go,
                                     Clock::time_point now) const noexcept {
    if (e == Extra::kNone || fits_after(busy_until_ + wire_.goal_write, e, torque_write))
      return GoalWrite::kAlways;
    return waited_too_long(now) && !must_go ? GoalWrite::kGiveWay : GoalWrite::kUnlessUnchanged;
  }
  // The extra was made (`ran`), or wanted and deferred, or not wanted.
  void settle(Extra e, bool ran, Clock::time_point now) noexcept {
    if (e == Extra::kNone || ran) {
      waiting_since_ = now;
    } else {
      ++extra_deferred_;
    }
  }
  void count_extra() noexcept { ++extra_done_; }

  [[nodiscard]] std::uint64_t extra_done() const noexcept { return extra_done_; }
  [[nodiscard]] std::uint64_t extra_deferred() const noexcept { return extra_deferred_; }
  [[nodiscard]] std::uint64_t reads_given_way() const noexcept { return reads_given_way_; }

 private:
  [[nodiscard]] bool fits_after(Clock::time_point busy, Extra e, bool torque_write) const noexcept {
    if (e == Extra::kProcedure && torque_write) return busy + wire_.torque_write <= end_;
    return busy + wire_.small_exchange + kTurnaround <= end_;
  }
  [[nodiscard]] bool waited_too_long(Clock::time_point now) const noexcept {
    return std::chrono::duration<double>(now - waiting_since_).count() > kMaxExtraWait;
  }

  const BusMaster::WireTimes& wire_;
  double period_;                      // [s]
  Clock::time_point end_{};            // the exchanges are over by then (steady clock)
  Clock::time_point busy_until_{};     // the bus is busy until then
  Clock::time_point saved_end_{};      // while an extra takes the read's place
  Clock::time_point waiting_since_{};  // trajectory clock: the extra waits since
  std::uint64_t extra_deferred_ = 0;
  std::uint64_t extra_done_ = 0;
  std::uint64_t reads_given_way_ = 0;
};

}  // namespace armlab::controller
