// BusBudget without a bus: wire times and time points in, the cycle's decisions out.
#include "armlab/controller/bus_budget.hpp"

#include <gtest/gtest.h>

namespace armlab::controller {
namespace {

using Clock = BusBudget::Clock;
using std::chrono::microseconds;

class BusBudgetTest : public ::testing::Test {
 protected:
  BusBudgetTest() {
    // About the RX200's figures at 1 Mbps.
    wire_.state_read = microseconds(900);
    wire_.goal_write = microseconds(600);
    wire_.arm_goal_write = microseconds(400);
    wire_.torque_write = microseconds(200);
    wire_.small_exchange = microseconds(300);
  }
  Clock::time_point at_us(long us) const { return t0_ + microseconds(us); }
  BusMaster::WireTimes wire_{};
  double period_ = 0.002;  // [s] 500 Hz: the bus work ends 100 us before the deadline
  BusBudget budget_{wire_, period_};
  Clock::time_point t0_ = Clock::time_point{} + std::chrono::seconds(100);
};

TEST_F(BusBudgetTest, TheExtraIsTheMostUrgentOne) {
  EXPECT_EQ(BusBudget::choose(true, true, true), Extra::kProcedure);
  EXPECT_EQ(BusBudget::choose(false, true, true), Extra::kHardwareError);
  EXPECT_EQ(BusBudget::choose(false, false, true), Extra::kHealth);
  EXPECT_EQ(BusBudget::choose(false, false, false), Extra::kNone);
}

TEST_F(BusBudgetTest, TheBusWorkEndsAMarginBeforeTheDeadline) {
  budget_.begin(at_us(2000));
  EXPECT_EQ(budget_.end(), at_us(1900)) << "5 % of 2 ms before";
  // The read leaves room for the arm's goal write after it.
  EXPECT_EQ(budget_.read_deadline(at_us(0)), at_us(1500));
  // A late start still gives the replies their wire time and turnaround.
  EXPECT_EQ(budget_.read_deadline(at_us(1200)), at_us(1200 + 900 + 150));
}

TEST_F(BusBudgetTest, AnExtraFitsOnlyWithItsWireTimeAndTurnaroundLeft) {
  budget_.begin(at_us(2000));  // end at 1900 us
  budget_.busy_from(at_us(1400));
  EXPECT_TRUE(budget_.fits(Extra::kHealth, false)) << "1400 + 300 + 150 <= 1900";
  budget_.busy_from(at_us(1451));
  EXPECT_FALSE(budget_.fits(Extra::kHealth, false));
  // A torque Sync Write has no reply: its wire time alone.
  EXPECT_TRUE(budget_.fits(Extra::kProcedure, true)) << "1451 + 200 <= 1900";
  budget_.goals_written(at_us(1000));
  EXPECT_FALSE(budget_.fits(Extra::kHealth, false)) << "busy until 1600: 1600 + 450 > 1900";
}

TEST_F(BusBudgetTest, TheGoalWriteGivesWayOnlyWhenBothDoNotFit) {
  const Clock::time_point now = at_us(0);
  budget_.begin(at_us(2000));
  budget_.settle(Extra::kNone, false, now);  // nothing waits
  budget_.busy_from(at_us(850));
  EXPECT_EQ(budget_.goal_write(Extra::kNone, false, false, now), GoalWrite::kAlways);
  EXPECT_EQ(budget_.goal_write(Extra::kHealth, false, false, now), GoalWrite::kAlways)
      << "850 + 600 + 300 + 150 <= 1900";
  budget_.busy_from(at_us(851));
  EXPECT_EQ(budget_.goal_write(Extra::kHealth, false, false, now), GoalWrite::kUnlessUnchanged);
  // Once the extra has waited more than kMaxExtraWait, a changed goal gives way as well;
  // goals that torque goes on over never do.
  const Clock::time_point later = now + std::chrono::milliseconds(51);
  EXPECT_EQ(budget_.goal_write(Extra::kHealth, false, false, later), GoalWrite::kGiveWay);
  EXPECT_EQ(budget_.goal_write(Extra::kHealth, false, true, later), GoalWrite::kUnlessUnchanged);
}

TEST_F(BusBudgetTest, AnExtraDeferredIsCountedAndItsWaitGoesOn) {
  const Clock::time_point now = at_us(0);
  budget_.settle(Extra::kNone, false, now);
  budget_.settle(Extra::kHealth, false, now + std::chrono::milliseconds(10));
  budget_.settle(Extra::kHealth, false, now + std::chrono::milliseconds(20));
  EXPECT_EQ(budget_.extra_deferred(), 2U);
  budget_.begin(at_us(2000));
  budget_.busy_from(at_us(1800));
  EXPECT_EQ(budget_.goal_write(Extra::kHealth, false, false, now + std::chrono::milliseconds(40)),
            GoalWrite::kUnlessUnchanged)
      << "waiting since the first cycle: 40 ms";
  EXPECT_EQ(budget_.goal_write(Extra::kHealth, false, false, now + std::chrono::milliseconds(60)),
            GoalWrite::kGiveWay);
  budget_.settle(Extra::kHealth, true, now + std::chrono::milliseconds(60));
  EXPECT_EQ(budget_.goal_write(Extra::kHealth, false, false, now + std::chrono::milliseconds(61)),
            GoalWrite::kUnlessUnchanged)
      << "made: the wait starts again";
}

TEST_F(BusBudgetTest, AnOverdueExtraTakesTheReadsPlaceOnlyWhenBothCannotFit) {
  const Clock::time_point now = at_us(0);
  budget_.settle(Extra::kNone, false, now);
  const Clock::time_point overdue = now + std::chrono::milliseconds(51);
  budget_.begin(at_us(2000));
  // 0 + 900 + 300 + 2 * 150 <= 1900: both fit, the read goes first.
  EXPECT_FALSE(budget_.read_gives_way(at_us(0), Extra::kHealth, overdue));
  // From 500 us on they do not: the overdue extra goes instead, not one that is not overdue.
  EXPECT_TRUE(budget_.read_gives_way(at_us(500), Extra::kHealth, overdue));
  EXPECT_FALSE(budget_.read_gives_way(at_us(500), Extra::kHealth, now));
  EXPECT_FALSE(budget_.read_gives_way(at_us(500), Extra::kNone, overdue));
  // In the read's place its exchange must leave the arm's goal write room.
  budget_.begin_in_read_place(at_us(500));
  EXPECT_EQ(budget_.end(), at_us(1500));
  budget_.end_in_read_place(overdue);
  EXPECT_EQ(budget_.end(), at_us(1900));
  EXPECT_EQ(budget_.reads_given_way(), 1U);
  EXPECT_FALSE(budget_.read_gives_way(at_us(500), Extra::kHealth, overdue)) << "it waits anew";
}

}  // namespace
}  // namespace armlab::controller
