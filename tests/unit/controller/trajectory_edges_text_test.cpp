// Refusals at the edges of the numbers (issue 32, finding 8): waypoints next to no time apart,
// values near 1e300, a time just past the longest trajectory, tolerances that would switch the
// aborts off. Every number in a refusal is finite or named as not, short, and told apart from
// the limit it is compared with.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <memory>
#include <string>

#include "armlab/common/arm_config.hpp"
#include "armlab/controller/command_codec.hpp"
#include "controller.pb.h"

namespace armlab::controller {
namespace {

namespace pb = armlab::controller::v1;
using testing::HasSubstr;
using testing::Not;

const ArmConfig& config() {
  static const ArmConfig c = load_arm_config(ARMLAB_SOURCE_DIR "/config/rx200.yaml");
  return c;
}

// The waist through `times` (s) to `positions` (rad).
pb::JointTrajectory waist(std::initializer_list<double> times,
                          std::initializer_list<double> positions) {
  pb::JointTrajectory m;
  m.add_joint_names("waist");
  auto p = positions.begin();
  for (const double t : times) {
    pb::Waypoint* w = m.add_points();
    w->set_time_from_start(t);
    w->add_positions(*p++);
  }
  return m;
}

std::string refusal(const pb::JointTrajectory& m) {
  auto t = std::make_unique<Trajectory>();
  const JointVector held{};
  return decode_trajectory(config(), JointLimits::from(config()), 0.005, m, held, *t);
}

// No "nan", no run of 20 digits.
void expect_readable(const std::string& text) {
  EXPECT_THAT(text, Not(HasSubstr("nan"))) << text;
  EXPECT_THAT(text, Not(testing::ContainsRegex("[0-9]{20}"))) << text;
  EXPECT_LT(text.size(), 200U) << text;
}

TEST(TrajectoryEdgesText, WaypointsNextToNoTimeApartAreRefusedByTheShortestSegmentRule) {
  const double tiny = std::numeric_limits<double>::denorm_min();  // 5e-324
  for (const auto interpolation : {pb::INTERPOLATION_DEFAULT, pb::INTERPOLATION_LINEAR}) {
    pb::JointTrajectory m = waist({1.0, 1.0 + 2.3e-16, 2.0}, {0.1, 0.2, 0.3});
    m.set_interpolation(interpolation);
    const std::string r = refusal(m);
    EXPECT_THAT(r, HasSubstr("waypoint 1:")) << r;
    EXPECT_THAT(r, HasSubstr("waypoints must be at least 0.0001 s apart")) << r;
    expect_readable(r);
  }
  const std::string first = refusal(waist({tiny, 1.0}, {0.1, 0.2}));
  EXPECT_THAT(first, HasSubstr("waypoint 0: time_from_start 4.94066e-324 s is only"));
  EXPECT_THAT(first, HasSubstr("after the start"));
  expect_readable(first);
  // And 0.1 ms apart is taken (then judged by the velocity limit like any other)
  EXPECT_EQ(refusal(waist({1.0, 1.0001}, {0.1, 0.1})), "");
}

TEST(TrajectoryEdgesText, HugeValuesPrintInScientificNotation) {
  const std::string r = refusal(waist({1.0}, {1e300}));
  EXPECT_EQ(r, "waypoint 0: waist 1.000e+300 rad exceeds upper limit 3.1416 rad");
  expect_readable(r);
  const std::string low = refusal(waist({1.0}, {-1e300}));
  EXPECT_THAT(low, HasSubstr("-1.000e+300 rad is below lower limit -3.1416 rad"));
}

TEST(TrajectoryEdgesText, AValueJustPastItsLimitIsToldApartFromIt) {
  const std::string r = refusal(waist({3600.000001}, {0.1}));
  EXPECT_EQ(r,
            "waypoint 0: time_from_start 3600.000001 s is beyond the longest trajectory, 3600 s");
  const std::string pos = refusal(waist({1.0}, {3.14159265358979 + 1e-9}));
  EXPECT_THAT(pos, Not(HasSubstr("3.1416 rad exceeds upper limit 3.1416"))) << pos;
}

TEST(TrajectoryEdgesText, TolerancesAreBoundedToAPhysicalMaximum) {
  struct Case {
    void (pb::JointTrajectory::*set)(double);
    double value;
    std::string want;
  };
  const Case cases[] = {
      {&pb::JointTrajectory::set_path_tolerance, 1e308,
       "path_tolerance 1e+308 rad exceeds the largest allowed, 0.5 rad"},
      {&pb::JointTrajectory::set_goal_tolerance, 0.6,
       "goal_tolerance 0.6 rad exceeds the largest allowed, 0.5 rad"},
      {&pb::JointTrajectory::set_goal_time_tolerance, 1e300,
       "goal_time_tolerance 1e+300 s exceeds the largest allowed, 60 s"},
  };
  for (const Case& c : cases) {
    pb::JointTrajectory m = waist({1.0}, {0.1});
    (m.*c.set)(c.value);
    const std::string r = refusal(m);
    EXPECT_THAT(r, HasSubstr(c.want));
    expect_readable(r);
  }
  pb::JointTrajectory at_max = waist({1.0}, {0.1});
  at_max.set_path_tolerance(0.5);
  at_max.set_goal_tolerance(0.5);
  at_max.set_goal_time_tolerance(60);
  EXPECT_EQ(refusal(at_max), "");
}

}  // namespace
}  // namespace armlab::controller
