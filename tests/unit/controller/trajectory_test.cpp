// Unit tests of the trajectory library (controller/src/trajectory.cpp): the polynomial
// segments' boundary values, continuity and exact waypoint values of every interpolation on
// seeded random trajectories, replacement from a mid-trajectory setpoint, velocity and
// acceleration limits sampled at the loop rate, the validation messages for every rule, and
// joints a trajectory does not name braking to rest.
//
// Random tests: ARMLAB_RANDOM_CASES raises the case count, ARMLAB_RANDOM_SEED picks another
// seed; every failure prints the seed, the case and the numbers.
#include "armlab/controller/trajectory.hpp"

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
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "support/trajectory_cases.hpp"

namespace armlab::controller {
namespace {

using namespace trajectory_test;  // NOLINT: the shared helpers

// --- 1. segment math -----------------------------------------------------------------------

TEST(TrajectorySegments, CubicHermiteHitsItsBoundaryValues) {
  const std::uint32_t seed = env_or("ARMLAB_RANDOM_SEED", kDefaultSeed);
  const std::uint32_t cases = 5 * env_or("ARMLAB_RANDOM_CASES", kDefaultCases);
  std::mt19937 rng(seed);
  for (std::uint32_t c = 0; c < cases && !HasFailure(); ++c) {
    // Given joint-sized data and a segment of 0.2 .. 3 s
    const double p0 = uniform(rng, -3, 3), v0 = uniform(rng, -3, 3);
    const double p1 = uniform(rng, -3, 3), v1 = uniform(rng, -3, 3);
    const double T = uniform(rng, 0.2, 3);
    // When sampled at both ends
    const SegmentSample s0 = cubic_hermite(p0, v0, p1, v1, T, 0);
    const SegmentSample sT = cubic_hermite(p0, v0, p1, v1, T, T);
    // Then position and velocity match the data
    const std::string at = "seed " + std::to_string(seed) + " case " + std::to_string(c);
    EXPECT_NEAR(s0.p, p0, 1e-12) << at;
    EXPECT_NEAR(s0.v, v0, 1e-12) << at;
    EXPECT_NEAR(sT.p, p1, 1e-12) << at << " T " << T;
    EXPECT_NEAR(sT.v, v1, 1e-12) << at << " T " << T;
    // And inside, it is the Hermite basis polynomial, with v and a its derivatives
    const double t = uniform(rng, 0, T);
    const double u = t / T;
    const double h00 = 2 * u * u * u - 3 * u * u + 1, h10 = u * u * u - 2 * u * u + u;
    const double h01 = -2 * u * u * u + 3 * u * u, h11 = u * u * u - u * u;
    const SegmentSample s = cubic_hermite(p0, v0, p1, v1, T, t);
    EXPECT_NEAR(s.p, h00 * p0 + h10 * T * v0 + h01 * p1 + h11 * T * v1, 1e-9) << at << " t " << t;
    const double h = 1e-6;
    const SegmentSample lo = cubic_hermite(p0, v0, p1, v1, T, t - h);
    const SegmentSample hi = cubic_hermite(p0, v0, p1, v1, T, t + h);
    EXPECT_NEAR(s.v, (hi.p - lo.p) / (2 * h), 1e-5) << at << " t " << t;
    EXPECT_NEAR(s.a, (hi.v - lo.v) / (2 * h), 1e-5) << at << " t " << t;
  }
}

TEST(TrajectorySegments, QuinticHitsItsBoundaryValues) {
  const std::uint32_t seed = env_or("ARMLAB_RANDOM_SEED", kDefaultSeed) + 1;
  const std::uint32_t cases = 5 * env_or("ARMLAB_RANDOM_CASES", kDefaultCases);
  std::mt19937 rng(seed);
  for (std::uint32_t c = 0; c < cases && !HasFailure(); ++c) {
    // Given joint-sized data (a within the arm's acceleration limits) and 0.5 .. 3 s
    const double p0 = uniform(rng, -3, 3), v0 = uniform(rng, -3, 3), a0 = uniform(rng, -10, 10);
    const double p1 = uniform(rng, -3, 3), v1 = uniform(rng, -3, 3), a1 = uniform(rng, -10, 10);
    const double T = uniform(rng, 0.5, 3);
    // When sampled at both ends
    const SegmentSample s0 = quintic(p0, v0, a0, p1, v1, a1, T, 0);
    const SegmentSample sT = quintic(p0, v0, a0, p1, v1, a1, T, T);
    // Then position, velocity and acceleration match the data (to 1e-12 for segments of
    // 1 s and more; rounding in the coefficients grows as 1/T and 1/T^2 in v and a)
    const std::string at = "seed " + std::to_string(seed) + " case " + std::to_string(c);
    const double tol_v = 1e-12 * std::max(1.0, 1 / T);
    const double tol_a = 1e-12 * std::max(1.0, 1 / (T * T));
    EXPECT_NEAR(s0.p, p0, 1e-12) << at;
    EXPECT_NEAR(s0.v, v0, 1e-12) << at;
    EXPECT_NEAR(s0.a, a0, 1e-12) << at;
    EXPECT_NEAR(sT.p, p1, 1e-12) << at << " T " << T;
    EXPECT_NEAR(sT.v, v1, tol_v) << at << " T " << T;
    EXPECT_NEAR(sT.a, a1, tol_a) << at << " T " << T;
    // And inside, v and a are the derivatives of p and v
    const double t = uniform(rng, 0, T);
    const double h = 1e-6;
    const SegmentSample s = quintic(p0, v0, a0, p1, v1, a1, T, t);
    const SegmentSample lo = quintic(p0, v0, a0, p1, v1, a1, T, t - h);
    const SegmentSample hi = quintic(p0, v0, a0, p1, v1, a1, T, t + h);
    EXPECT_NEAR(s.v, (hi.p - lo.p) / (2 * h), 1e-5) << at << " t " << t;
    EXPECT_NEAR(s.a, (hi.v - lo.v) / (2 * h), 1e-4) << at << " t " << t;
  }
}

TEST(TrajectorySegments, BrakeReachesRestAfterVOverAWithVSquaredOverTwoAThenHolds) {
  const std::uint32_t seed = env_or("ARMLAB_RANDOM_SEED", kDefaultSeed) + 2;
  const std::uint32_t cases = 5 * env_or("ARMLAB_RANDOM_CASES", kDefaultCases);
  std::mt19937 rng(seed);
  for (std::uint32_t c = 0; c < cases && !HasFailure(); ++c) {
    // Given a joint moving at v0 (either sign) and a braking acceleration a
    const double p0 = uniform(rng, -3, 3);
    const double v0 = (rng() % 2 == 0 ? 1.0 : -1.0) * uniform(rng, 0.05, 3.14);
    const double a = uniform(rng, 1, 20);
    const double stop = std::abs(v0) / a;
    const double distance = v0 * std::abs(v0) / (2 * a);  // signed
    const std::string at = "seed " + std::to_string(seed) + " case " + std::to_string(c) + " v0 " +
                           std::to_string(v0) + " a " + std::to_string(a);
    // When it brakes: half way it has half the speed and decelerates at a
    const SegmentSample mid = brake(p0, v0, a, stop / 2);
    EXPECT_NEAR(mid.v, v0 / 2, 1e-12) << at;
    EXPECT_NEAR(mid.a, v0 > 0 ? -a : a, 1e-12) << at;
    EXPECT_NEAR(mid.p, p0 + 0.75 * distance, 1e-12) << at;
    // Then it is at rest at |v0|/a, v0^2/(2a) further on
    const SegmentSample end = brake(p0, v0, a, stop);
    EXPECT_NEAR(end.p - p0, distance, 1e-12) << at;
    EXPECT_EQ(end.v, 0.0) << at;
    EXPECT_EQ(end.a, 0.0) << at;
    const SegmentSample just_before = brake(p0, v0, a, stop * (1 - 1e-9));
    EXPECT_NEAR(just_before.p, end.p, 1e-12) << at;
    EXPECT_NEAR(just_before.v, 0.0, 1e-8) << at;
    // And never turns round on the way, and holds afterwards
    double previous_speed = std::abs(v0);
    for (int i = 0; i <= 100; ++i) {
      const SegmentSample s = brake(p0, v0, a, stop * i / 100.0);
      EXPECT_GE(s.v * v0, 0.0) << at << " i " << i;
      EXPECT_LE(std::abs(s.v), previous_speed + 1e-12) << at << " i " << i;
      previous_speed = std::abs(s.v);
    }
    for (const double later : {stop + 1e-9, stop + 0.5, 10 * stop, 1e3}) {
      const SegmentSample s = brake(p0, v0, a, later);
      EXPECT_NEAR(s.p, p0 + distance, 1e-12) << at << " t " << later;
      EXPECT_EQ(s.v, 0.0) << at << " t " << later;
      EXPECT_EQ(s.a, 0.0) << at << " t " << later;
    }
  }
  // A joint at rest stays where it is
  const SegmentSample rest = brake(0.7, 0.0, 6.0, 0.3);
  EXPECT_EQ(rest.p, 0.7);
  EXPECT_EQ(rest.v, 0.0);
  EXPECT_EQ(rest.a, 0.0);
}

// --- 2. continuity and exact boundary values -------------------------------------------------

// Continuity across `time` (from time - 1e-9 to time + 1e-9) of every active joint.
void expect_continuous(const TrajectoryExecutor& ex, double time, bool velocity, bool acceleration,
                       const std::string& at) {
  constexpr double kEps = 1e-9;
  Setpoint before, after;
  ex.sample(time - kEps, before);
  ex.sample(time + kEps, after);
  for (std::size_t j = 0; j < ex.trajectory().joints; ++j) {
    const std::string what = at + " t " + std::to_string(time) + " " + joint_name(j);
    EXPECT_NEAR(after.position[j], before.position[j], 1e-7) << what << ": position jumps";
    if (velocity) {
      EXPECT_NEAR(after.velocity[j], before.velocity[j], 1e-6) << what << ": velocity jumps";
    }
    if (acceleration) {
      EXPECT_NEAR(after.acceleration[j], before.acceleration[j], 1e-6)
          << what << ": acceleration jumps";
    }
  }
}

TEST(TrajectoryContinuity, EachInterpolationIsContinuousWhereItPromisesAndHitsItsWaypoints) {
  const std::uint32_t seed = env_or("ARMLAB_RANDOM_SEED", kDefaultSeed) + 3;
  const std::uint32_t cases = env_or("ARMLAB_RANDOM_CASES", kDefaultCases);
  std::mt19937 rng(seed);
  auto ex = std::make_unique<TrajectoryExecutor>();
  for (const Interpolation interpolation : kInterpolations) {
    for (std::uint32_t c = 0; c < cases && !HasFailure(); ++c) {
      const std::string at = where(seed, c, interpolation);
      // Given a random trajectory well inside the limits, started from a moving setpoint
      const Setpoint from = random_start(rng, kGentle);
      const auto t = random_trajectory(rng, interpolation, from, kGentle);
      const Rejection v = validate_waypoints(*t, limits(), loop_dt());
      ASSERT_TRUE(v.ok()) << at << ": " << describe(v, config());
      const Rejection r = ex->start(*t, from, limits());
      ASSERT_TRUE(r.ok()) << at << ": " << describe(r, config());
      ASSERT_TRUE(ex->active()) << at;
      const bool c1 = interpolation != Interpolation::kLinear;
      const bool c2 = interpolation == Interpolation::kQuintic;

      // Then at t = 0 it is the start setpoint, and leaves it continuously
      Setpoint s;
      ex->sample(0.0, s);
      for (std::size_t j = 0; j < t->joints; ++j) {
        EXPECT_EQ(s.position[j], from.position[j]) << at << " " << joint_name(j);
        EXPECT_EQ(s.velocity[j], from.velocity[j]) << at << " " << joint_name(j);
        EXPECT_EQ(s.acceleration[j], from.acceleration[j]) << at << " " << joint_name(j);
      }
      expect_continuous(*ex, 0.0, true, c2, at);

      // And across every waypoint: position always; velocity for C1 interpolations and, for
      // every one, from the start segment into waypoint 0; acceleration for quintic
      const std::size_t last = t->size - 1;
      for (std::size_t k = 0; k < t->size; ++k) {
        const Waypoint& w = t->points[k];
        const std::string wat = at + " waypoint " + std::to_string(k);
        const bool linear_kink = !c1 && k > 0;  // linear: velocity steps (to 0 at the end)
        expect_continuous(*ex, w.time, !linear_kink, c2, wat);
        // And exactly at the waypoint time it is at the waypoint
        ex->sample(w.time, s);
        for (std::size_t j = 0; j < t->joints; ++j) {
          const std::string jat = wat + " " + joint_name(j);
          EXPECT_NEAR(s.position[j], w.position[j], 1e-9) << jat;
          if (gives_velocities(interpolation)) {
            EXPECT_NEAR(s.velocity[j], w.velocity[j], 1e-9) << jat;
          }
          if (interpolation == Interpolation::kQuintic) {
            EXPECT_NEAR(s.acceleration[j], w.acceleration[j], 1e-9) << jat;
          }
          if (interpolation == Interpolation::kCubic) {
            EXPECT_NEAR(s.velocity[j], documented_cubic_velocity(*t, from, k, j), 1e-9) << jat;
          }
        }
        // And linear runs at the segment's slope in between
        if (interpolation == Interpolation::kLinear && k > 0) {
          const Waypoint& w0 = t->points[k - 1];
          ex->sample((w0.time + w.time) / 2, s);
          for (std::size_t j = 0; j < t->joints; ++j) {
            const double slope = (w.position[j] - w0.position[j]) / (w.time - w0.time);
            EXPECT_NEAR(s.velocity[j], slope, 1e-9) << wat << " " << joint_name(j);
            EXPECT_NEAR(s.position[j], (w0.position[j] + w.position[j]) / 2, 1e-9)
                << wat << " " << joint_name(j);
          }
        }
      }

      // And from the last waypoint's time on it holds the last waypoint at rest
      const Waypoint& end = t->points[last];
      EXPECT_DOUBLE_EQ(ex->duration(), end.time) << at;
      for (const double after : {end.time, end.time + 1e-9, end.time + loop_dt(), end.time + 100}) {
        ex->sample(after, s);
        for (std::size_t j = 0; j < t->joints; ++j) {
          EXPECT_EQ(s.position[j], end.position[j]) << at << " t " << after << " " << joint_name(j);
          EXPECT_EQ(s.velocity[j], 0.0) << at << " t " << after << " " << joint_name(j);
          EXPECT_EQ(s.acceleration[j], 0.0) << at << " t " << after << " " << joint_name(j);
        }
      }
    }
  }
}

// --- 3. replacement --------------------------------------------------------------------------

TEST(TrajectoryReplacement, StartingFromAMidTrajectorySetpointDoesNotJump) {
  const std::uint32_t seed = env_or("ARMLAB_RANDOM_SEED", kDefaultSeed) + 4;
  const std::uint32_t cases = std::max(1U, env_or("ARMLAB_RANDOM_CASES", kDefaultCases) / 4);
  std::mt19937 rng(seed);
  auto first = std::make_unique<TrajectoryExecutor>();
  auto second = std::make_unique<TrajectoryExecutor>();
  const double dt = loop_dt();
  for (const Interpolation ia : kInterpolations) {
    for (const Interpolation ib : kInterpolations) {
      for (std::uint32_t c = 0; c < cases && !HasFailure(); ++c) {
        const std::string at = where(seed, c, ia) + " replaced by " + name(ib);
        // Given trajectory A running, sampled at some time t1 (maybe still before waypoint 0)
        const Setpoint from = random_start(rng, kGentle);
        const auto a = random_trajectory(rng, ia, from, kGentle);
        ASSERT_TRUE(validate_waypoints(*a, limits(), dt).ok()) << at;
        ASSERT_TRUE(first->start(*a, from, limits()).ok()) << at;
        const double t1 = uniform(rng, 0.01, first->duration() - 0.01);
        Setpoint at_t1;
        first->sample(t1, at_t1);
        // When trajectory B starts from that setpoint in a second executor
        const auto b = random_trajectory(rng, ib, at_t1, kGentle);
        const Rejection vb = validate_waypoints(*b, limits(), dt);
        ASSERT_TRUE(vb.ok()) << at << ": " << describe(vb, config());
        const Rejection rb = second->start(*b, at_t1, limits());
        ASSERT_TRUE(rb.ok()) << at << " t1 " << t1 << ": " << describe(rb, config());
        // Then B at 0 is A at t1, and a moment later it is still close
        Setpoint b0, b_small, b_tick;
        second->sample(0.0, b0);
        second->sample(1e-6, b_small);
        second->sample(dt, b_tick);
        for (std::size_t j = 0; j < b->joints; ++j) {
          const std::string jat = at + " t1 " + std::to_string(t1) + " " + joint_name(j);
          EXPECT_NEAR(b0.position[j], at_t1.position[j], 1e-9) << jat;
          EXPECT_NEAR(b0.velocity[j], at_t1.velocity[j], 1e-9) << jat;
          if (ib == Interpolation::kQuintic) {
            EXPECT_NEAR(b0.acceleration[j], at_t1.acceleration[j], 1e-9) << jat;
          }
          EXPECT_NEAR(b_small.position[j], at_t1.position[j],
                      std::abs(at_t1.velocity[j]) * 1e-6 + 1e-9)
              << jat << " at 1e-6 s";
          EXPECT_NEAR(b_small.velocity[j], at_t1.velocity[j], limits().acceleration[j] * 1e-6)
              << jat << " at 1e-6 s";
          EXPECT_NEAR(b_tick.position[j], at_t1.position[j], limits().velocity[j] * dt)
              << jat << " one tick later";
          EXPECT_NEAR(b_tick.velocity[j], at_t1.velocity[j],
                      limits().acceleration[j] * dt * (1 + 1e-6))
              << jat << " one tick later";
        }
      }
    }
  }
}

// --- 4. limits at the loop rate --------------------------------------------------------------

TEST(TrajectoryLimits, AcceptedTrajectoriesStayWithinLimitsAtTheLoopRate) {
  const std::uint32_t seed = env_or("ARMLAB_RANDOM_SEED", kDefaultSeed) + 5;
  const std::uint32_t cases = 5 * env_or("ARMLAB_RANDOM_CASES", kDefaultCases);
  std::mt19937 rng(seed);
  auto ex = std::make_unique<TrajectoryExecutor>();
  const double dt = loop_dt();
  for (const Interpolation interpolation : kInterpolations) {
    std::uint32_t accepted = 0;
    std::uint32_t rejected = 0;
    int failures = 0;  // reported cases, to keep the output readable
    for (std::uint32_t c = 0; c < cases; ++c) {
      // Given a bold random trajectory that both checks accept
      const Shape shape = scaled(kBold, uniform(rng, 0.05, 1.0));
      const Setpoint from = random_start(rng, shape);
      const auto t = random_trajectory(rng, interpolation, from, shape);
      if (!validate_waypoints(*t, limits(), dt).ok() || !ex->start(*t, from, limits()).ok()) {
        ++rejected;
        continue;
      }
      ++accepted;
      // When the loop samples it every period from its start to past its end
      const auto ticks = static_cast<std::size_t>(std::ceil(ex->duration() / dt)) + 2;
      bool reported = false;
      for (std::size_t n = 0; n <= ticks && !reported; ++n) {
        const double time = static_cast<double>(n) * dt;
        Setpoint s;
        ex->sample(time, s);
        // Then no active joint exceeds its velocity or acceleration limit
        for (std::size_t j = 0; j < t->joints && !reported; ++j) {
          const bool v_ok = within(s.velocity[j], limits().velocity[j]);
          const bool a_ok = within(s.acceleration[j], limits().acceleration[j]);
          if (!v_ok || !a_ok) {
            reported = true;
            if (++failures <= 5) {
              ADD_FAILURE() << where(seed, c, interpolation) << " t " << time << " "
                            << joint_name(j) << ": velocity " << s.velocity[j] << " (limit "
                            << limits().velocity[j] << "), acceleration " << s.acceleration[j]
                            << " (limit " << limits().acceleration[j] << ")";
            }
          }
        }
      }
    }
    EXPECT_EQ(failures, 0) << name(interpolation) << ": accepted trajectories over a limit";
    // The shapes must exercise both outcomes, or the test proves nothing
    EXPECT_GT(accepted, cases / 10) << name(interpolation) << " accepted " << accepted;
    EXPECT_GT(rejected, cases / 10) << name(interpolation) << " rejected " << rejected;
  }
}

TEST(TrajectoryStart, SignChangesFindEveryRootOfAPolynomialInsideItsInterval) {
  const std::uint32_t seed = env_or("ARMLAB_RANDOM_SEED", kDefaultSeed) + 11;
  std::mt19937 rng(seed);
  for (std::uint32_t c = 0; c < 20 * env_or("ARMLAB_RANDOM_CASES", kDefaultCases); ++c) {
    // Given k (t - r1) ... (t - rn), n <= 5 distinct roots, some outside (0, T)
    const double T = uniform(rng, 0.1, 5);
    const int n = 1 + static_cast<int>(c % 5);
    std::vector<double> roots;
    Polynomial p;
    p.degree = 0;
    p.c[0] = uniform(rng, 0.5, 3) * (c % 2 == 0 ? 1 : -1);
    for (int i = 0; i < n; ++i) {
      const double r = uniform(rng, -0.5 * T, 1.5 * T);
      roots.push_back(r);
      Polynomial q;
      q.degree = p.degree + 1;
      for (int k = 0; k <= p.degree; ++k) {
        q.c[static_cast<std::size_t>(k + 1)] += p.c[static_cast<std::size_t>(k)];
        q.c[static_cast<std::size_t>(k)] -= r * p.c[static_cast<std::size_t>(k)];
      }
      p = q;
    }
    std::sort(roots.begin(), roots.end());
    std::vector<double> inside;
    for (const double r : roots) {
      if (r > 1e-6 * T && r < T - 1e-6 * T) inside.push_back(r);
    }
    // Closely spaced roots make a sign change too small to see: skip those cases
    bool separated = true;
    for (std::size_t i = 1; i < roots.size(); ++i) separated &= roots[i] - roots[i - 1] > 1e-3 * T;
    if (!separated) continue;
    // When its sign changes on (0, T) are found
    std::array<double, 5> found{};
    const std::size_t m = sign_changes(p, T, found);
    // Then they are exactly the roots inside, in order
    const std::string at = "seed " + std::to_string(seed) + " case " + std::to_string(c);
    ASSERT_EQ(m, inside.size()) << at << " T " << T;
    for (std::size_t i = 0; i < m; ++i) EXPECT_NEAR(found[i], inside[i], 1e-9 * T) << at;
  }
}

TEST(TrajectoryStart, TheClosedFormStartCheckAgreesWithDenseSampling) {
  const std::uint32_t seed = env_or("ARMLAB_RANDOM_SEED", kDefaultSeed) + 13;
  const std::uint32_t cases = 3 * env_or("ARMLAB_RANDOM_CASES", kDefaultCases);
  std::mt19937 rng(seed);
  auto ex = std::make_unique<TrajectoryExecutor>();
  for (const Interpolation interpolation : kInterpolations) {
    int accepted = 0;
    int rejected = 0;
    for (std::uint32_t c = 0; c < cases && !HasFailure(); ++c) {
      // Given a bold random start and trajectory
      const Shape shape = scaled(kBold, uniform(rng, 0.05, 1.0));
      const Setpoint from = random_start(rng, shape);
      const auto t = random_trajectory(rng, interpolation, from, shape);
      if (!validate_waypoints(*t, limits(), loop_dt()).ok()) continue;
      // When its start is checked in closed form, and sampled 20,000 times over the first
      // two segments
      const Rejection r = ex->start(*t, from, limits());
      const double end = t->size > 1 ? t->points[1].time : t->points[0].time;
      double worst = 0;  // the largest overshoot of a limit, as a share of it
      for (int i = 1; i <= 20000; ++i) {
        const double time = end * i / 20000.0;
        Setpoint s;
        ex->sample(time, s);
        for (std::size_t j = 0; j < t->joints; ++j) {
          if (!t->active[j]) continue;
          worst = std::max({worst, std::abs(s.velocity[j]) / limits().velocity[j] - 1,
                            std::abs(s.acceleration[j]) / limits().acceleration[j] - 1,
                            (s.position[j] - limits().upper[j]) / limits().upper[j],
                            (limits().lower[j] - s.position[j]) / -limits().lower[j]});
        }
      }
      const std::string at = where(seed, c, interpolation);
      // Then an accepted start never exceeds a limit between the samples, and a refused one
      // does, at the instant and by the value the refusal names
      if (r.ok()) {
        ++accepted;
        EXPECT_LE(worst, 1e-5) << at << ": accepted, yet sampled over a limit by " << worst;
        continue;
      }
      ++rejected;
      if (r.rule == Rejection::Rule::kNotFinite) continue;
      EXPECT_GT(std::abs(r.value), std::abs(r.limit)) << at << " " << describe(r, config());
      EXPECT_LE(r.time, end + 1e-12) << at << " " << describe(r, config());
      if (worst < -1e-4) {
        ADD_FAILURE() << at << ": refused (" << describe(r, config())
                      << ") although dense sampling stays within " << worst;
      }
    }
    EXPECT_GT(accepted, 0) << name(interpolation);
    EXPECT_GT(rejected, 0) << name(interpolation);
  }
}

TEST(TrajectoryInactiveJoints, BrakeFromTheirStartVelocityToRestThenHold) {
  // Given a setpoint with every joint moving (wrist_rotate at rest) and a trajectory naming
  // only waist and elbow; the others' waypoint values are out of range and must not matter
  Setpoint from;
  from.position = {0.1, -1.0, 0.4, 0.8, 1.0};
  from.velocity = {0.3, 1.2, -0.5, -2.0, 0.0};
  from.acceleration = {0.0, 0.5, 0.0, -1.0, 0.0};
  auto t = home_trajectory();
  t->active = {};
  t->active[kWaist] = true;
  t->active[kElbow] = true;
  const double targets[] = {0.3, 0.6, 0.5};
  for (std::size_t k = 0; k < t->size; ++k) {
    for (const std::size_t j : {kShoulder, kWristAngle, kWristRotate})
      t->points[k].position[j] = 100;
    t->points[k].position[kWaist] = targets[k];
    t->points[k].position[kElbow] = -targets[k];
  }
  const Rejection v = validate_waypoints(*t, limits(), loop_dt());
  ASSERT_TRUE(v.ok()) << describe(v, config());
  auto ex = std::make_unique<TrajectoryExecutor>();
  const Rejection r = ex->start(*t, from, limits());
  ASSERT_TRUE(r.ok()) << describe(r, config());

  // When sampled every loop period until well after the end
  const double dt = loop_dt();
  const auto ticks = static_cast<std::size_t>(std::ceil((ex->duration() + 1) / dt));
  for (std::size_t n = 0; n <= ticks; ++n) {
    const double time = static_cast<double>(n) * dt;
    Setpoint s;
    ex->sample(time, s);
    // Then each unnamed joint brakes at its acceleration limit to rest v0^2/(2a) on, and holds
    for (const std::size_t j : {kShoulder, kWristAngle, kWristRotate}) {
      const double v0 = from.velocity[j];
      const double a = limits().acceleration[j];
      const double dir = v0 > 0 ? 1.0 : v0 < 0 ? -1.0 : 0.0;
      const double stop = std::abs(v0) / a;
      const double tb = std::min(time, stop);
      const double p = from.position[j] + v0 * tb - dir * 0.5 * a * tb * tb;
      const double vel = time < stop ? v0 - dir * a * time : 0.0;
      const std::string at = "t " + std::to_string(time) + " " + joint_name(j);
      EXPECT_NEAR(s.position[j], p, 1e-9) << at;
      EXPECT_NEAR(s.velocity[j], vel, 1e-9) << at;
      EXPECT_TRUE(within(s.acceleration[j], a)) << at << " acceleration " << s.acceleration[j];
      if (time >= stop) {
        EXPECT_NEAR(s.position[j], from.position[j] + v0 * std::abs(v0) / (2 * a), 1e-9) << at;
        EXPECT_EQ(s.velocity[j], 0.0) << at;
        EXPECT_EQ(s.acceleration[j], 0.0) << at;
      }
    }
    // And the named joints follow the trajectory to its end
    if (time >= ex->duration()) {
      EXPECT_EQ(s.position[kWaist], 0.5) << "t " << time;
      EXPECT_EQ(s.position[kElbow], -0.5) << "t " << time;
    }
  }
  // The numbers the config gives: shoulder 1.2 rad/s at 6 rad/s^2 stops after 0.2 s, 0.12 rad on
  Setpoint s;
  ex->sample(0.2, s);
  EXPECT_NEAR(s.position[kShoulder], -1.0 + 0.12, 1e-9);
  EXPECT_NEAR(s.position[kWristAngle], 0.8 - 0.2, 1e-9);  // 2 rad/s at 10 rad/s^2
  EXPECT_EQ(s.position[kWristRotate], 1.0);
}

// --- open questions ----------------------------------------------------------------------
// A given nonzero final velocity would step to 0 at the end: it is rejected.

}  // namespace
}  // namespace armlab::controller
