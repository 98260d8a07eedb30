// Unit tests of the trajectory library's validation (controller/src/trajectory.cpp): the
// refusal of every rule, each message naming the waypoint, the joint, the value and the
// limit, and a rejected start leaving the running executor untouched.
//
// Random tests: ARMLAB_RANDOM_CASES raises the case count, ARMLAB_RANDOM_SEED picks another
// seed; every failure prints the seed, the case and the numbers.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <string>

#include "armlab/common/arm_config.hpp"
#include "armlab/controller/trajectory.hpp"
#include "support/trajectory_cases.hpp"

namespace armlab::controller {
namespace {

using namespace trajectory_test;  // NOLINT: the shared helpers

// --- 5. validation messages ------------------------------------------------------------------

TEST(TrajectoryValidation, TheLoadedLimitsAreTheArmJoints) {
  ASSERT_EQ(limits().joints, 5U);
  EXPECT_EQ(joint_name(kWaist), "waist");
  EXPECT_EQ(joint_name(kElbow), "elbow");
  EXPECT_EQ(joint_name(kWristRotate), "wrist_rotate");
  EXPECT_EQ(limits().upper[kElbow], config().joints[kElbow].upper);
  EXPECT_EQ(limits().lower[kShoulder], config().joints[kShoulder].lower);
  EXPECT_EQ(limits().velocity[kWaist], config().joints[kWaist].velocity_limit);
  EXPECT_EQ(limits().acceleration[kWristAngle], config().joints[kWristAngle].acceleration_limit);
  const auto t = home_trajectory();
  const Rejection r = validate_waypoints(*t, limits(), loop_dt());
  EXPECT_TRUE(r.ok()) << describe(r, config());
  EXPECT_EQ(describe(r, config()), "accepted");
}

TEST(TrajectoryValidation, EmptyIsRejected) {
  auto t = home_trajectory();
  t->size = 0;
  const Rejection r = validate_waypoints(*t, limits(), loop_dt());
  EXPECT_STREQ(name(r.rule), name(Rule::kEmpty));
  EXPECT_EQ(describe(r, config()), "trajectory has no waypoints");
}

TEST(TrajectoryValidation, TooManyWaypointsIsRejectedAndTheMaximumAccepted) {
  // Given the most waypoints a trajectory may hold, 1 s apart, then one more
  auto t = home_trajectory();
  t->size = kMaxWaypoints;
  for (std::size_t k = 0; k < t->size; ++k) t->points[k].time = static_cast<double>(k + 1);
  const Rejection full = validate_waypoints(*t, limits(), loop_dt());
  EXPECT_TRUE(full.ok()) << describe(full, config());
  t->size = kMaxWaypoints + 1;
  const Rejection r = validate_waypoints(*t, limits(), loop_dt());
  EXPECT_STREQ(name(r.rule), name(Rule::kTooManyWaypoints));
  EXPECT_EQ(r.value, static_cast<double>(kMaxWaypoints + 1));
  EXPECT_EQ(r.limit, static_cast<double>(kMaxWaypoints));
  const std::string m = describe(r, config());
  EXPECT_THAT(m, HasSubstr("513 waypoints"));
  EXPECT_THAT(m, HasSubstr("at most 512"));
}

TEST(TrajectoryValidation, NotFiniteNamesWaypointAndJoint) {
  auto t = home_trajectory();
  t->points[1].position[kElbow] = std::numeric_limits<double>::quiet_NaN();
  const Rejection r = validate_waypoints(*t, limits(), loop_dt());
  EXPECT_STREQ(name(r.rule), name(Rule::kNotFinite));
  EXPECT_EQ(r.waypoint, 1U);
  EXPECT_EQ(r.joint, kElbow);
  const std::string m = describe(r, config());
  EXPECT_THAT(m, HasSubstr("waypoint 1"));
  EXPECT_THAT(m, HasSubstr("elbow"));
  EXPECT_THAT(m, HasSubstr("not a finite number"));

  // An infinite velocity of a Hermite trajectory, too
  auto h = home_trajectory(Interpolation::kCubicHermite);
  h->points[2].velocity[kWristAngle] = std::numeric_limits<double>::infinity();
  const Rejection rh = validate_waypoints(*h, limits(), loop_dt());
  EXPECT_STREQ(name(rh.rule), name(Rule::kNotFinite));
  EXPECT_THAT(describe(rh, config()), HasSubstr("waypoint 2: wrist_angle"));
}

TEST(TrajectoryValidation, TimeNotIncreasingGivesBothTimes) {
  for (const double time : {2.0, 1.5}) {
    auto t = home_trajectory();
    t->points[2].time = time;  // waypoint 1 is at 2 s
    const Rejection r = validate_waypoints(*t, limits(), loop_dt());
    EXPECT_STREQ(name(r.rule), name(Rule::kTimeNotIncreasing)) << time;
    EXPECT_EQ(r.waypoint, 2U);
    const std::string m = describe(r, config());
    EXPECT_THAT(m, HasSubstr("waypoint 2"));
    EXPECT_THAT(m, HasSubstr("time_from_start " + std::string(time == 2.0 ? "2" : "1.5") + " s"));
    EXPECT_THAT(m, HasSubstr("is not after the previous waypoint's 2 s"));
  }
}

TEST(TrajectoryValidation, FirstTimeMustBePositive) {
  for (const double time : {0.0, -0.5}) {
    auto t = home_trajectory();
    t->points[0].time = time;
    const Rejection r = validate_waypoints(*t, limits(), loop_dt());
    EXPECT_STREQ(name(r.rule), name(Rule::kFirstTimeNotPositive)) << time;
    EXPECT_EQ(r.waypoint, 0U);
    const std::string m = describe(r, config());
    EXPECT_THAT(m, HasSubstr("waypoint 0"));
    EXPECT_THAT(m, HasSubstr("time_from_start " + std::string(time == 0.0 ? "0" : "-0.5") + " s"));
    EXPECT_THAT(m, HasSubstr("must be greater than 0"));
  }
}

TEST(TrajectoryValidation, BelowLowerLimitNamesJointValueAndLimit) {
  auto t = home_trajectory();
  t->points[1].position[kShoulder] = -2.0;
  const Rejection r = validate_waypoints(*t, limits(), loop_dt());
  EXPECT_STREQ(name(r.rule), name(Rule::kBelowLowerLimit));
  EXPECT_EQ(r.waypoint, 1U);
  EXPECT_EQ(r.joint, kShoulder);
  EXPECT_EQ(r.value, -2.0);
  EXPECT_EQ(r.limit, config().joints[kShoulder].lower);
  const std::string m = describe(r, config());
  EXPECT_THAT(m, HasSubstr("waypoint 1"));
  EXPECT_THAT(m, HasSubstr("shoulder -2 rad"));
  EXPECT_THAT(m, HasSubstr("is below lower limit -1.885 rad"));  // -1.88496
}

TEST(TrajectoryValidation, AboveUpperLimitNamesJointValueAndLimit) {
  auto t = home_trajectory();
  t->points[1].position[kElbow] = 1.9;
  const Rejection r = validate_waypoints(*t, limits(), loop_dt());
  EXPECT_STREQ(name(r.rule), name(Rule::kAboveUpperLimit));
  EXPECT_EQ(r.waypoint, 1U);
  EXPECT_EQ(r.joint, kElbow);
  EXPECT_EQ(r.value, 1.9);
  EXPECT_EQ(r.limit, config().joints[kElbow].upper);
  const std::string m = describe(r, config());
  EXPECT_THAT(m, HasSubstr("waypoint 1"));
  EXPECT_THAT(m, HasSubstr("elbow"));
  EXPECT_THAT(m, HasSubstr("exceeds upper limit"));
  EXPECT_EQ(m, "waypoint 1: elbow 1.9 rad exceeds upper limit 1.6232 rad");  // 1.62316
}

TEST(TrajectoryValidation, TooFastLaterSegmentIsAVelocityLimit) {
  // Given the waist crossing 6 rad in 2.5 s between rest at waypoints 1 and 2 (cubic: peak
  // 1.5 * 6 / 2.5 = 3.6 rad/s over 3.14; acceleration at most 6 * 6 / 2.5^2 = 5.76 under 8)
  auto t = home_trajectory();
  t->points[0].position[kWaist] = -3.0;
  t->points[1].position[kWaist] = -3.0;
  t->points[2].position[kWaist] = 3.0;
  t->points[2].time = 4.5;
  const Rejection r = validate_waypoints(*t, limits(), loop_dt());
  EXPECT_STREQ(name(r.rule), name(Rule::kVelocityLimit)) << describe(r, config());
  EXPECT_EQ(r.waypoint, 2U);
  EXPECT_EQ(r.joint, kWaist);
  EXPECT_GT(r.value, limits().velocity[kWaist]);
  EXPECT_LE(r.value, 3.6 + 1e-9);
  EXPECT_GT(r.time, 2.0);
  EXPECT_LT(r.time, 4.5);
  const std::string m = describe(r, config());
  EXPECT_THAT(m, HasSubstr("waypoint 2"));
  EXPECT_THAT(m, HasSubstr("waist velocity"));
  EXPECT_THAT(m, HasSubstr("exceeds limit 3.14 rad/s"));

  // Linear: 1 rad in 0.1 s is 10 rad/s from t = 2 s
  auto l = home_trajectory(Interpolation::kLinear);
  l->points[2].position[kWaist] = 1.0;
  l->points[2].time = 2.1;
  const Rejection rl = validate_waypoints(*l, limits(), loop_dt());
  EXPECT_STREQ(name(rl.rule), name(Rule::kVelocityLimit));
  EXPECT_NEAR(rl.value, 10.0, 1e-9);
  EXPECT_EQ(describe(rl, config()),
            "waypoint 2: waist velocity 10 rad/s at t=2 s exceeds limit 3.14 rad/s");

  // Hermite: a given waypoint velocity over the limit
  auto h = home_trajectory(Interpolation::kCubicHermite);
  h->points[1].velocity[kElbow] = -4.0;
  const Rejection rh = validate_waypoints(*h, limits(), loop_dt());
  EXPECT_STREQ(name(rh.rule), name(Rule::kVelocityLimit));
  EXPECT_EQ(rh.waypoint, 1U);
  EXPECT_EQ(rh.joint, kElbow);
  EXPECT_THAT(describe(rh, config()), HasSubstr("waypoint 1: elbow velocity -4 rad/s"));
}

TEST(TrajectoryValidation, TooSoonFirstWaypointIsRejectedByStart) {
  auto ex = std::make_unique<TrajectoryExecutor>();
  Setpoint from;  // at rest at home
  from.position[kWaist] = -3.0;

  // Given one waypoint 6 rad away at 2.5 s: positions fine, the start segment too fast
  auto t = home_trajectory();
  t->size = 1;
  t->points[0].position[kWaist] = 3.0;
  t->points[0].time = 2.5;
  const Rejection v = validate_waypoints(*t, limits(), loop_dt());
  ASSERT_TRUE(v.ok()) << describe(v, config());
  const Rejection r = ex->start(*t, from, limits());
  EXPECT_STREQ(name(r.rule), name(Rule::kVelocityLimit)) << describe(r, config());
  EXPECT_EQ(r.waypoint, 0U);
  EXPECT_EQ(r.joint, kWaist);
  EXPECT_GT(r.value, limits().velocity[kWaist]);
  EXPECT_FALSE(ex->active());
  const std::string m = describe(r, config());
  EXPECT_THAT(m, HasSubstr("waypoint 0"));
  EXPECT_THAT(m, HasSubstr("waist velocity"));
  EXPECT_THAT(m, HasSubstr("exceeds limit 3.14 rad/s"));

  // Given waypoint 0 half a radian away after 0.1 s: the cubic starts at 6 * 0.5 / 0.1^2 =
  // 300 rad/s^2 and falls 6000 rad/s^3 (t = 0 samples the start setpoint itself, so the
  // first sample over the limit may be the one at t = dt: 270 rad/s^2)
  auto soon = home_trajectory();
  for (std::size_t k = 0; k < soon->size; ++k) soon->points[k].position[kWaist] = 0.5;
  soon->points[0].time = 0.1;
  Setpoint rest;
  ASSERT_TRUE(validate_waypoints(*soon, limits(), loop_dt()).ok());
  const Rejection ra = ex->start(*soon, rest, limits());
  EXPECT_STREQ(name(ra.rule), name(Rule::kAccelerationLimit)) << describe(ra, config());
  EXPECT_EQ(ra.waypoint, 0U);
  EXPECT_EQ(ra.joint, kWaist);
  EXPECT_GT(ra.value, limits().acceleration[kWaist]);
  EXPECT_LE(ra.value, 300.0 + 1e-6);
  EXPECT_LE(ra.time, loop_dt() + 1e-12);
  const std::string ma = describe(ra, config());
  EXPECT_THAT(ma, HasSubstr("waypoint 0: waist acceleration"));
  EXPECT_THAT(ma, HasSubstr("exceeds limit 8 rad/s^2"));
  EXPECT_FALSE(ex->active());
}

TEST(TrajectoryValidation, TooHighAccelerationIsRejected) {
  // Given the waist at rest at waypoint 1 and 0.2 rad further 0.2 s later: 30 rad/s^2
  auto t = home_trajectory();
  t->points[2].position[kWaist] = 0.2;
  t->points[2].time = 2.2;
  const Rejection r = validate_waypoints(*t, limits(), loop_dt());
  EXPECT_STREQ(name(r.rule), name(Rule::kAccelerationLimit)) << describe(r, config());
  EXPECT_EQ(r.waypoint, 2U);
  EXPECT_EQ(r.joint, kWaist);
  EXPECT_NEAR(r.value, 30.0, 1e-6);
  EXPECT_EQ(r.limit, limits().acceleration[kWaist]);
  EXPECT_EQ(describe(r, config()),
            "waypoint 2: waist acceleration 30 rad/s^2 at t=2 s exceeds limit 8 rad/s^2");

  // Quintic: a given waypoint acceleration over the limit
  auto q = home_trajectory(Interpolation::kQuintic);
  q->points[1].acceleration[kWristAngle] = 12.0;
  const Rejection rq = validate_waypoints(*q, limits(), loop_dt());
  EXPECT_STREQ(name(rq.rule), name(Rule::kAccelerationLimit));
  EXPECT_EQ(rq.waypoint, 1U);
  EXPECT_EQ(rq.joint, kWristAngle);
  EXPECT_THAT(
      describe(rq, config()),
      HasSubstr("waypoint 1: wrist_angle acceleration 12 rad/s^2 at t=2 s exceeds limit 10"));
}

TEST(TrajectoryValidation, RejectedStartLeavesTheRunningExecutorUntouched) {
  // Given trajectory A running in one executor
  std::mt19937 rng(kDefaultSeed + 6);
  const Setpoint from = random_start(rng, kGentle);
  const auto a = random_trajectory(rng, Interpolation::kQuintic, from, kGentle);
  auto running = std::make_unique<TrajectoryExecutor>();
  ASSERT_TRUE(running->start(*a, from, limits()).ok());
  const double times[] = {0.0, 0.3, a->points[0].time, running->duration() / 2,
                          running->duration() + 1};
  std::array<Setpoint, 5> before{};
  for (std::size_t i = 0; i < before.size(); ++i) running->sample(times[i], before[i]);

  // When a too-soon trajectory is started into the spare executor
  auto bad = home_trajectory();
  for (std::size_t k = 0; k < bad->size; ++k) bad->points[k].position[kElbow] = 0.5;
  bad->points[0].time = 0.05;
  bad->id = a->id + 1;
  auto spare = std::make_unique<TrajectoryExecutor>();
  Setpoint now;
  running->sample(0.3, now);
  const Rejection r = spare->start(*bad, now, limits());

  // Then it is refused, the spare is inactive and A runs on unchanged
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(spare->active());
  EXPECT_TRUE(running->active());
  EXPECT_EQ(running->trajectory().id, a->id);
  for (std::size_t i = 0; i < before.size(); ++i) {
    Setpoint after;
    running->sample(times[i], after);
    for (std::size_t j = 0; j < a->joints; ++j) {
      EXPECT_EQ(after.position[j], before[i].position[j])
          << "t " << times[i] << " " << joint_name(j);
      EXPECT_EQ(after.velocity[j], before[i].velocity[j])
          << "t " << times[i] << " " << joint_name(j);
      EXPECT_EQ(after.acceleration[j], before[i].acceleration[j])
          << "t " << times[i] << " " << joint_name(j);
    }
  }

  // And the same rejection in the running executor itself stops it (hence the spare)
  EXPECT_FALSE(running->start(*bad, now, limits()).ok());
  EXPECT_FALSE(running->active());
}

// --- 6. joints a trajectory does not name -----------------------------------------------------

TEST(TrajectoryValidation, NonzeroFinalVelocityIsRejectedOrReachedContinuously) {
  // Given a Hermite trajectory whose last waypoint is passed at 0.3 rad/s
  auto t = home_trajectory(Interpolation::kCubicHermite);
  t->size = 2;
  t->points[0] = Waypoint{};
  t->points[0].time = 1.0;
  t->points[1] = Waypoint{};
  t->points[1].time = 2.0;
  t->points[1].position[kWaist] = 0.2;
  t->points[1].velocity[kWaist] = 0.3;
  auto ex = std::make_unique<TrajectoryExecutor>();
  const Rejection r = validate_waypoints(*t, limits(), loop_dt());
  EXPECT_EQ(r.rule, Rejection::Rule::kFinalNotAtRest);
  if (!r.ok()) return;  // rejecting it is an answer
  if (!ex->start(*t, Setpoint{}, limits()).ok()) return;
  // When accepted, then its velocity must not jump at the end
  Setpoint before, after;
  ex->sample(2.0 - 1e-9, before);
  ex->sample(2.0 + 1e-9, after);
  EXPECT_NEAR(after.velocity[kWaist], before.velocity[kWaist], 1e-6)
      << "accepted, then the waist velocity steps from " << before.velocity[kWaist] << " to "
      << after.velocity[kWaist] << " rad/s at the last waypoint";
}

// The segment from the present state is checked right after its start too (a loop that
// samples at measured elapsed times would command that acceleration).
TEST(TrajectoryValidation, FirstSegmentAccelerationIsCheckedRightAfterTheStart) {
  // Given rest, then the waist at 0.028 rad and 0.42 rad/s after 0.1 s: a(0+) = 2 * 0.42 /
  // 0.1 = 8.4 rad/s^2 over the limit 8, a(dt) = 7.98 under it
  auto t = home_trajectory(Interpolation::kCubicHermite);
  t->size = 2;
  t->points[0] = Waypoint{};
  t->points[0].time = 0.1;
  t->points[0].position[kWaist] = 0.028;
  t->points[0].velocity[kWaist] = 0.42;
  t->points[1] = Waypoint{};
  t->points[1].time = 0.5;
  t->points[1].position[kWaist] = 0.112;
  auto ex = std::make_unique<TrajectoryExecutor>();
  if (!validate_waypoints(*t, limits(), loop_dt()).ok()) return;
  if (!ex->start(*t, Setpoint{}, limits()).ok()) return;
  // When accepted, then right after the start it is within the acceleration limit
  Setpoint s;
  ex->sample(1e-4, s);
  EXPECT_TRUE(within(s.acceleration[kWaist], limits().acceleration[kWaist]))
      << "accepted, then at t = 1e-4 s the waist acceleration is " << s.acceleration[kWaist]
      << " rad/s^2, limit " << limits().acceleration[kWaist];
}

}  // namespace
}  // namespace armlab::controller
