#include "armlab/controller/bus_budget.hpp"

namespace armlab::controller {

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

}  // namespace armlab::controller
