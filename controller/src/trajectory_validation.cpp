// Validation of a trajectory at the door (validate_waypoints) and the words of a refusal
// (describe): outside the loop. The executor's start check is in trajectory.cpp.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "armlab/controller/trajectory.hpp"
#include "trajectory_checks.hpp"

namespace armlab::controller {

using detail::check_position;
using detail::check_sample;
using detail::derived_velocity;
using detail::finite;

namespace {

// A value as people read it: `decimals` places, trailing zeros trimmed, for magnitudes
// from 1e-4 to 1e6; four significant digits in scientific notation outside them (never a
// 300-digit number); "NaN", "inf" and "-inf" for what is not finite.
std::string num(double v, int decimals = 4) {
  if (std::isnan(v)) return "nan";  // never "-nan"
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::ostringstream s;
  const double a = std::abs(v);
  if (a != 0 && (a >= 1e6 || a < 1e-4)) {
    s.precision(std::max(3, decimals - 1));
    s << std::scientific << v;
    return s.str();
  }
  s.precision(decimals);
  s << std::fixed << v;
  std::string out = s.str();
  while (out.size() > 1 && out.back() == '0') out.pop_back();
  if (!out.empty() && out.back() == '.') out.pop_back();
  return out == "-0" ? "0" : out;
}

// `v` with as many digits as it takes to tell it from `limit` (at least num's four), so that
// a refusal never reads "3600 s is beyond 3600 s".
std::string beside(double v, double limit) {
  std::string out = num(v);
  for (int d = 5; d <= 17 && v != limit && out == num(limit, d - 1); ++d) out = num(v, d);
  return out;
}

const char* field_name(Rejection::Field f) {
  switch (f) {
    case Rejection::Field::kPosition:
      return "position";
    case Rejection::Field::kVelocity:
      return "velocity";
    case Rejection::Field::kAcceleration:
      return "acceleration";
    case Rejection::Field::kTime:
      return "time_from_start";
  }
  return "value";
}

// The first of a waypoint's values for joint j that is not finite, as a rejection.
Rejection not_finite(const Waypoint& w, std::size_t k, std::size_t j) {
  Rejection r{Rejection::Rule::kNotFinite, k, j};
  if (!finite(w.position[j])) {
    r.value = w.position[j];
  } else if (!finite(w.velocity[j])) {
    r.value = w.velocity[j];
    r.field = Rejection::Field::kVelocity;
  } else if (!finite(w.acceleration[j])) {
    r.value = w.acceleration[j];
    r.field = Rejection::Field::kAcceleration;
  } else {
    r.rule = Rejection::Rule::kNone;
  }
  return r;
}

// Samples per segment: every loop period, but at most kMaxSamples (a long, slow segment is
// then checked on a coarser grid plus its ends).
constexpr int kMaxSamples = 4000;
int sample_count(double T, double dt) {
  return std::clamp(static_cast<int>(std::ceil(std::min(T / dt, 1e9))), 1, kMaxSamples);
}

// Samples segment k-1 -> k (k >= 1) of joint j at dt and checks the limits.
Rejection check_segment(const Trajectory& t, std::size_t k, std::size_t j, double v0, double a0,
                        double v1, double a1, const JointLimits& limits, double dt) {
  const Waypoint& w0 = t.points[k - 1];
  const Waypoint& w1 = t.points[k];
  const double T = w1.time - w0.time;
  if (t.interpolation == Interpolation::kLinear) {
    const double v = (w1.position[j] - w0.position[j]) / T;
    return check_sample(v, 0, false, k, j, w0.time, limits);
  }
  const int steps = sample_count(T, dt);
  const double step = T / steps;
  for (int i = 0; i <= steps; ++i) {
    const double s = std::min(T, i * step);
    const SegmentSample x = t.interpolation == Interpolation::kQuintic
                                ? quintic(w0.position[j], v0, a0, w1.position[j], v1, a1, T, s)
                                : cubic_hermite(w0.position[j], v0, w1.position[j], v1, T, s);
    Rejection r = check_sample(x.v, x.a, true, k, j, w0.time + s, limits);
    if (r.ok()) r = check_position(x.p, k, j, w0.time + s, limits);
    if (!r.ok()) return r;
  }
  return {};
}

// Waypoint k's time_from_start: finite, within kMaxDuration, after the one before (or after
// 0) by at least kMinSegment.
Rejection check_time(const Trajectory& t, std::size_t k) {
  const Waypoint& w = t.points[k];
  if (!finite(w.time)) {
    Rejection r{Rejection::Rule::kNotFinite, k, 0, w.time};
    r.field = Rejection::Field::kTime;
    return r;
  }
  if (w.time > kMaxDuration) return {Rejection::Rule::kTooLong, k, 0, w.time, kMaxDuration};
  if (k == 0 && w.time <= 0) return {Rejection::Rule::kFirstTimeNotPositive, 0, 0, w.time};
  if (k > 0 && w.time <= t.points[k - 1].time)
    return {Rejection::Rule::kTimeNotIncreasing, k, 0, w.time, t.points[k - 1].time};
  const double gap = k == 0 ? w.time : w.time - t.points[k - 1].time;
  // (A gap written as 0.0001 may come out a rounding below it.)
  if (gap < kMinSegment * (1 - 1e-9))
    return {Rejection::Rule::kSegmentTooShort, k, 0, gap, kMinSegment, w.time};
  return {};
}

}  // namespace

std::string describe(const Rejection& r, const ArmConfig& config) {
  const std::string joint = r.joint < config.joints.size() ? config.joints[r.joint].name
                                                           : "joint " + std::to_string(r.joint);
  const std::string at = "waypoint " + std::to_string(r.waypoint) + ": ";
  switch (r.rule) {
    case Rejection::Rule::kNone:
      return "accepted";
    case Rejection::Rule::kEmpty:
      return "trajectory has no waypoints";
    case Rejection::Rule::kTooManyWaypoints:
      return "trajectory has " + num(r.value) + " waypoints; at most " + num(r.limit) +
             " are allowed";
    case Rejection::Rule::kNotFinite:
      if (r.field == Rejection::Field::kTime)
        return at + "time_from_start is " + num(r.value) + ", not a finite number";
      return at + joint + " " + field_name(r.field) + " is " + num(r.value) +
             ", not a finite number";
    case Rejection::Rule::kTimeNotIncreasing:
      return at + "time_from_start " + beside(r.value, r.limit) +
             " s is not after the previous waypoint's " + num(r.limit) + " s";
    case Rejection::Rule::kFirstTimeNotPositive:
      return at + "time_from_start " + num(r.value) + " s must be greater than 0";
    case Rejection::Rule::kBelowLowerLimit:
      return at + joint + " " + beside(r.value, r.limit) + " rad is below lower limit " +
             num(r.limit) + " rad";
    case Rejection::Rule::kAboveUpperLimit:
      return at + joint + " " + beside(r.value, r.limit) + " rad exceeds upper limit " +
             num(r.limit) + " rad";
    case Rejection::Rule::kVelocityLimit:
      return at + joint + " velocity " + beside(r.value, r.limit) + " rad/s at t=" + num(r.time) +
             " s exceeds limit " + num(r.limit) + " rad/s";
    case Rejection::Rule::kTooLong:
      return at + "time_from_start " + beside(r.value, r.limit) +
             " s is beyond the longest trajectory, " + num(r.limit) + " s";
    case Rejection::Rule::kSegmentTooShort:
      return at + "time_from_start " + num(r.time, 6) + " s is only " + num(r.value) + " s after " +
             (r.waypoint == 0 ? std::string("the start") : "the previous waypoint") +
             "; waypoints must be at least " + num(r.limit) + " s apart";
    case Rejection::Rule::kFinalNotAtRest:
      return at + "the last waypoint must be at rest, but " + joint + " has " +
             field_name(r.field) + " " + num(r.value) +
             (r.field == Rejection::Field::kAcceleration ? " rad/s^2" : " rad/s");
    case Rejection::Rule::kAccelerationLimit:
      return at + joint + " acceleration " + beside(r.value, r.limit) +
             " rad/s^2 at t=" + num(r.time) + " s exceeds limit " + num(r.limit) + " rad/s^2";
  }
  return "rejected";
}

Rejection validate_waypoints(const Trajectory& t, const JointLimits& limits, double dt) noexcept {
  if (t.size == 0) return {Rejection::Rule::kEmpty};
  if (t.size > kMaxWaypoints) {
    return {Rejection::Rule::kTooManyWaypoints, 0, 0, static_cast<double>(t.size),
            static_cast<double>(kMaxWaypoints)};
  }
  for (std::size_t k = 0; k < t.size; ++k) {
    const Waypoint& w = t.points[k];
    if (const Rejection r = check_time(t, k); !r.ok()) return r;
    for (std::size_t j = 0; j < t.joints; ++j) {
      if (!t.active[j]) continue;
      if (const Rejection r = not_finite(w, k, j); !r.ok()) return r;
      if (w.position[j] < limits.lower[j])
        return {Rejection::Rule::kBelowLowerLimit, k, j, w.position[j], limits.lower[j]};
      if (w.position[j] > limits.upper[j])
        return {Rejection::Rule::kAboveUpperLimit, k, j, w.position[j], limits.upper[j]};
      const bool given_v = t.interpolation == Interpolation::kCubicHermite ||
                           t.interpolation == Interpolation::kQuintic;
      if (given_v) {
        const Rejection r =
            check_sample(w.velocity[j], w.acceleration[j],
                         t.interpolation == Interpolation::kQuintic, k, j, w.time, limits);
        if (!r.ok()) return r;
        if (k + 1 == t.size && (w.velocity[j] != 0 || w.acceleration[j] != 0)) {
          Rejection rest{Rejection::Rule::kFinalNotAtRest, k, j,
                         w.velocity[j] != 0 ? w.velocity[j] : w.acceleration[j]};
          if (w.velocity[j] == 0) rest.field = Rejection::Field::kAcceleration;
          if (w.velocity[j] != 0) rest.field = Rejection::Field::kVelocity;
          return rest;
        }
      }
    }
  }
  // Segments between waypoints; the one from waypoint 0 to 1 depends (for cubic) on the
  // state the trajectory starts from and is checked in start().
  for (std::size_t k = 2; k < t.size; ++k) {
    for (std::size_t j = 0; j < t.joints; ++j) {
      if (!t.active[j]) continue;
      double v0 = t.points[k - 1].velocity[j];
      double v1 = t.points[k].velocity[j];
      if (t.interpolation == Interpolation::kCubic || t.interpolation == Interpolation::kLinear) {
        v0 = derived_velocity(t, k - 1, j, 0, 0);
        v1 = derived_velocity(t, k, j, 0, 0);
      }
      const Rejection r = check_segment(t, k, j, v0, t.points[k - 1].acceleration[j], v1,
                                        t.points[k].acceleration[j], limits, dt);
      if (!r.ok()) return r;
    }
  }
  return {};
}

}  // namespace armlab::controller
