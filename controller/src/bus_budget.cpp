#include "armlab/controller/bus_budget.hpp"

#include <algorithm>

namespace armlab::controller {

Extra BusBudget::choose(bool procedure, bool alert, bool health_due) noexcept {
  if (procedure) return Extra::kProcedure;
  if (alert) return Extra::kHardwareError;
  return health_due ? Extra::kHealth : Extra::kNone;
}

void BusBudget::begin(Clock::time_point bus_deadline) noexcept {
  end_ = bus_deadline - std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(kPeriodMargin * period_));
}

bool BusBudget::read_gives_way(Clock::time_point start, Extra waiting,
                               Clock::time_point now) const noexcept {
  const bool holds_both = start + wire_.state_read + wire_.small_exchange + 2 * kTurnaround <= end_;
  return !holds_both && waiting != Extra::kNone && waited_too_long(now);
}

void BusBudget::begin_in_read_place(Clock::time_point start) noexcept {
  busy_until_ = start;
  saved_end_ = end_;
  end_ = saved_end_ - wire_.arm_goal_write;  // the goal write still fits after it
}

void BusBudget::end_in_read_place(Clock::time_point now) noexcept {
  end_ = saved_end_;
  waiting_since_ = now;
  ++reads_given_way_;
}

BusBudget::Clock::time_point BusBudget::read_deadline(Clock::time_point start) const noexcept {
  return std::max(end_ - wire_.arm_goal_write, start + wire_.state_read + kTurnaround);
}

bool BusBudget::fits(Extra e, bool torque_write) const noexcept {
  return fits_after(busy_until_, e, torque_write);
}

bool BusBudget::fits_after(Clock::time_point busy, Extra e, bool torque_write) const noexcept {
  if (e == Extra::kProcedure && torque_write) return busy + wire_.torque_write <= end_;
  return busy + wire_.small_exchange + kTurnaround <= end_;
}

GoalWrite BusBudget::goal_write(Extra e, bool torque_write, bool must_go,
                                Clock::time_point now) const noexcept {
  if (e == Extra::kNone) return GoalWrite::kAlways;
  if (fits_after(busy_until_ + wire_.goal_write, e, torque_write)) return GoalWrite::kAlways;
  return waited_too_long(now) && !must_go ? GoalWrite::kGiveWay : GoalWrite::kUnlessUnchanged;
}

void BusBudget::settle(Extra e, bool ran, Clock::time_point now) noexcept {
  if (e == Extra::kNone || ran) {
    waiting_since_ = now;
  } else {
    ++extra_deferred_;
  }
}

}  // namespace armlab::controller
