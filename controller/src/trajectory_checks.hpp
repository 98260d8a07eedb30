// The trajectory checks shared by validation (trajectory_validation.cpp) and the executor's
// start (trajectory.cpp): private to armlab::controller. Pure, no allocation.
#pragma once

#include <cmath>
#include <cstddef>

#include "armlab/controller/trajectory.hpp"

namespace armlab::controller::detail {

// Sampled limits get a little slack for rounding in the polynomials.
constexpr double kSlack = 1e-6;

inline bool finite(double v) {
  return std::isfinite(v);
}

// Velocity at waypoint k of a positions-only trajectory, given the state before it
// (position `prev_p` at time `prev_t`).
inline double derived_velocity(const Trajectory& t, std::size_t k, std::size_t j, double prev_p,
                               double prev_t) {
  const Waypoint& w = t.points[k];
  if (k + 1 >= t.size) return 0.0;  // the trajectory ends at rest
  const Waypoint& n = t.points[k + 1];
  const double slope_out = (n.position[j] - w.position[j]) / (n.time - w.time);
  if (t.interpolation == Interpolation::kLinear) return slope_out;
  const double p_before = k == 0 ? prev_p : t.points[k - 1].position[j];
  const double t_before = k == 0 ? prev_t : t.points[k - 1].time;
  const double in = w.position[j] - p_before;
  const double out = n.position[j] - w.position[j];
  if (in * out <= 0) return 0.0;  // a turning point: no overshoot
  return (n.position[j] - p_before) / (n.time - t_before);
}

// Written as !(x <= limit) so that a NaN fails too.
inline Rejection check_sample(double v, double a, bool check_acceleration, std::size_t waypoint,
                              std::size_t j, double time, const JointLimits& limits) {
  Rejection r;
  if (!(std::abs(v) <= limits.velocity[j] * (1 + kSlack) + kSlack)) {
    r = {Rejection::Rule::kVelocityLimit, waypoint, j, v, limits.velocity[j], time};
  } else if (check_acceleration &&
             !(std::abs(a) <= limits.acceleration[j] * (1 + kSlack) + kSlack)) {
    r = {Rejection::Rule::kAccelerationLimit, waypoint, j, a, limits.acceleration[j], time};
  }
  return r;
}

// A sampled position between waypoints must stay within the limits too (a curve can
// overshoot its waypoints).
inline Rejection check_position(double p, std::size_t waypoint, std::size_t j, double time,
                                const JointLimits& limits) {
  Rejection r;
  if (!(p >= limits.lower[j] - kSlack)) {
    r = {Rejection::Rule::kBelowLowerLimit, waypoint, j, p, limits.lower[j], time};
  } else if (!(p <= limits.upper[j] + kSlack)) {
    r = {Rejection::Rule::kAboveUpperLimit, waypoint, j, p, limits.upper[j], time};
  }
  return r;
}

}  // namespace armlab::controller::detail
