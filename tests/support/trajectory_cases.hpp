// Helpers of the trajectory tests (trajectory_test.cpp, trajectory_validation_test.cpp):
// the arm's limits, seeded random trajectory shapes, names for messages.
#pragma once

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
#include "support/env.hpp"

namespace armlab::controller::trajectory_test {

using testing::HasSubstr;
using Rule = Rejection::Rule;

inline const std::filesystem::path kConfigPath = ARMLAB_SOURCE_DIR "/config/rx200.yaml";

inline const ArmConfig& config() {
  static const ArmConfig c = load_arm_config(kConfigPath);
  return c;
}

inline const JointLimits& limits() {
  static const JointLimits l = JointLimits::from(config());
  return l;
}

// [s] the control loop period the controller validates and samples at.
inline double loop_dt() {
  return 1.0 / config().controller.rate;
}

inline constexpr std::size_t kWaist = 0;
inline constexpr std::size_t kShoulder = 1;
inline constexpr std::size_t kElbow = 2;
inline constexpr std::size_t kWristAngle = 3;
inline constexpr std::size_t kWristRotate = 4;

inline constexpr std::uint32_t kDefaultSeed = 20240917;
inline constexpr std::uint32_t kDefaultCases = 200;  // per interpolation (or pair of them)

using armlab::test::env_or;

inline constexpr std::array kInterpolations{Interpolation::kLinear, Interpolation::kCubic,
                                            Interpolation::kCubicHermite, Interpolation::kQuintic};

inline const char* name(Interpolation i) {
  switch (i) {
    case Interpolation::kLinear:
      return "linear";
    case Interpolation::kCubic:
      return "cubic";
    case Interpolation::kCubicHermite:
      return "cubic_hermite";
    case Interpolation::kQuintic:
      return "quintic";
  }
  return "?";
}

inline const char* name(Rule r) {
  switch (r) {
    case Rule::kNone:
      return "kNone";
    case Rule::kEmpty:
      return "kEmpty";
    case Rule::kTooManyWaypoints:
      return "kTooManyWaypoints";
    case Rule::kNotFinite:
      return "kNotFinite";
    case Rule::kTimeNotIncreasing:
      return "kTimeNotIncreasing";
    case Rule::kFirstTimeNotPositive:
      return "kFirstTimeNotPositive";
    case Rule::kBelowLowerLimit:
      return "kBelowLowerLimit";
    case Rule::kAboveUpperLimit:
      return "kAboveUpperLimit";
    case Rule::kVelocityLimit:
      return "kVelocityLimit";
    case Rule::kAccelerationLimit:
      return "kAccelerationLimit";
    case Rule::kFinalNotAtRest:
      return "kFinalNotAtRest";
    case Rule::kTooLong:
      return "kTooLong";
    case Rule::kSegmentTooShort:
      return "kSegmentTooShort";
  }
  return "?";
}

inline bool gives_velocities(Interpolation i) {
  return i == Interpolation::kCubicHermite || i == Interpolation::kQuintic;
}

inline std::string joint_name(std::size_t j) {
  return config().joints[j].name;
}

// The same slack the library grants sampled limits for rounding in the polynomials.
inline bool within(double value, double limit) {
  return std::abs(value) <= limit * (1 + 1e-6) + 1e-6;
}

// --- random trajectories -------------------------------------------------------------------

// How far random trajectories go: gentle ones stay well inside every limit, bold ones are
// often rejected and, when accepted, run close to the limits.
struct Shape {
  double min_segment;       // [s] time between waypoints (also start -> waypoint 0)
  double max_segment;       // [s]
  double max_step;          // [rad] per joint per segment
  double max_velocity;      // [rad/s] given waypoint velocities, start velocity
  double max_acceleration;  // [rad/s^2] given waypoint accelerations, start acceleration
  double margin;            // [rad] kept from the position limits
  std::size_t min_points;
  std::size_t max_points;
};
inline constexpr Shape kGentle{1.0, 1.5, 0.2, 0.2, 0.5, 0.3, 3, 8};
inline constexpr Shape kBold{0.25, 1.2, 1.2, 2.5, 5.0, 0.0, 2, 6};

// `s` with its steps, velocities and accelerations scaled by f.
inline Shape scaled(Shape s, double f) {
  s.max_step *= f;
  s.max_velocity *= f;
  s.max_acceleration *= f;
  return s;
}

inline double uniform(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

inline Setpoint random_start(std::mt19937& rng, const Shape& s) {
  Setpoint from;
  for (std::size_t j = 0; j < limits().joints; ++j) {
    from.position[j] = uniform(rng, limits().lower[j] + 0.5, limits().upper[j] - 0.5);
    from.velocity[j] = uniform(rng, -s.max_velocity, s.max_velocity);
    from.acceleration[j] = uniform(rng, -s.max_acceleration, s.max_acceleration);
  }
  return from;
}

// Every arm joint active; waypoint 0 near `from`; the last waypoint at rest (the library holds
// it with velocity 0 after the end).
inline std::unique_ptr<Trajectory> random_trajectory(std::mt19937& rng, Interpolation interpolation,
                                                     const Setpoint& from, const Shape& s) {
  auto t = std::make_unique<Trajectory>();
  t->id = rng();
  t->joints = limits().joints;
  t->interpolation = interpolation;
  t->size = std::uniform_int_distribution<std::size_t>(s.min_points, s.max_points)(rng);
  for (std::size_t j = 0; j < t->joints; ++j) t->active[j] = true;
  double time = 0;
  for (std::size_t k = 0; k < t->size; ++k) {
    Waypoint& w = t->points[k];
    time += uniform(rng, s.min_segment, s.max_segment);
    w.time = time;
    const bool last = k + 1 == t->size;
    for (std::size_t j = 0; j < t->joints; ++j) {
      const double previous = k == 0 ? from.position[j] : t->points[k - 1].position[j];
      w.position[j] = std::clamp(previous + uniform(rng, -s.max_step, s.max_step),
                                 limits().lower[j] + s.margin, limits().upper[j] - s.margin);
      if (gives_velocities(interpolation) && !last) {
        w.velocity[j] = uniform(rng, -s.max_velocity, s.max_velocity);
      }
      if (interpolation == Interpolation::kQuintic && !last) {
        w.acceleration[j] = uniform(rng, -s.max_acceleration, s.max_acceleration);
      }
    }
  }
  return t;
}

// What failed, for messages: seed, case, interpolation.
inline std::string where(std::uint32_t seed, std::uint32_t c, Interpolation i) {
  std::ostringstream s;
  s << "seed " << seed << " case " << c << " " << name(i);
  return s.str();
}

// Waypoint velocity of a positions-only cubic trajectory as the header documents it: from
// the neighbours (the start state before waypoint 0), 0 at a turning point and at the end.
inline double documented_cubic_velocity(const Trajectory& t, const Setpoint& from, std::size_t k,
                                        std::size_t j) {
  if (k + 1 >= t.size) return 0.0;
  const double p_before = k == 0 ? from.position[j] : t.points[k - 1].position[j];
  const double t_before = k == 0 ? 0.0 : t.points[k - 1].time;
  const double p = t.points[k].position[j];
  const double p_after = t.points[k + 1].position[j];
  if ((p - p_before) * (p_after - p) <= 0) return 0.0;
  return (p_after - p_before) / (t.points[k + 1].time - t_before);
}

// Three waypoints at home, 1 s apart, every arm joint active; valid from rest at home.
inline std::unique_ptr<Trajectory> home_trajectory(
    Interpolation interpolation = Interpolation::kCubic) {
  auto t = std::make_unique<Trajectory>();
  t->id = 7;
  t->joints = limits().joints;
  t->interpolation = interpolation;
  for (std::size_t j = 0; j < t->joints; ++j) t->active[j] = true;
  t->size = 3;
  for (std::size_t k = 0; k < t->size; ++k) t->points[k].time = static_cast<double>(k + 1);
  return t;
}

}  // namespace armlab::controller::trajectory_test
