#include "armlab/controller/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace armlab::controller {

namespace {

// Sampled limits get a little slack for rounding in the polynomials.
constexpr double kSlack = 1e-6;

bool finite(double v) {
  return std::isfinite(v);
}

std::string num(double v) {
  std::ostringstream s;
  s.precision(4);
  s << std::fixed << v;
  std::string out = s.str();
  while (out.size() > 1 && out.back() == '0') out.pop_back();
  if (!out.empty() && out.back() == '.') out.pop_back();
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

// Velocity at waypoint k of a positions-only trajectory, given the state before it
// (position `prev_p` at time `prev_t`).
double derived_velocity(const Trajectory& t, std::size_t k, std::size_t j, double prev_p,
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
Rejection check_sample(double v, double a, bool check_acceleration, std::size_t waypoint,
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
Rejection check_position(double p, std::size_t waypoint, std::size_t j, double time,
                         const JointLimits& limits) {
  Rejection r;
  if (!(p >= limits.lower[j] - kSlack)) {
    r = {Rejection::Rule::kBelowLowerLimit, waypoint, j, p, limits.lower[j], time};
  } else if (!(p <= limits.upper[j] + kSlack)) {
    r = {Rejection::Rule::kAboveUpperLimit, waypoint, j, p, limits.upper[j], time};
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

}  // namespace

SegmentSample cubic_hermite(double p0, double v0, double p1, double v1, double T,
                            double t) noexcept {
  // p(t) = p0 + v0 t + c2 t^2 + c3 t^3 matching p1, v1 at T.
  const double d = p1 - p0;
  const double c2 = (3 * d - (2 * v0 + v1) * T) / (T * T);
  const double c3 = (-2 * d + (v0 + v1) * T) / (T * T * T);
  return {p0 + t * (v0 + t * (c2 + t * c3)), v0 + t * (2 * c2 + 3 * c3 * t), 2 * c2 + 6 * c3 * t};
}

SegmentSample quintic(double p0, double v0, double a0, double p1, double v1, double a1, double T,
                      double t) noexcept {
  const double T2 = T * T;
  const double T3 = T2 * T;
  const double T4 = T3 * T;
  const double T5 = T4 * T;
  const double d = p1 - p0;
  const double c3 = (20 * d - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T2) / (2 * T3);
  const double c4 = (-30 * d + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T2) / (2 * T4);
  const double c5 = (12 * d - 6 * (v1 + v0) * T + (a1 - a0) * T2) / (2 * T5);
  const double c2 = a0 / 2;
  const double p = p0 + t * (v0 + t * (c2 + t * (c3 + t * (c4 + t * c5))));
  const double v = v0 + t * (2 * c2 + t * (3 * c3 + t * (4 * c4 + t * 5 * c5)));
  const double a = 2 * c2 + t * (6 * c3 + t * (12 * c4 + t * 20 * c5));
  return {p, v, a};
}

JointLimits JointLimits::from(const ArmConfig& config) {
  JointLimits l;
  l.joints = std::min(config.arm_joint_count(), kMaxJoints);
  for (std::size_t j = 0; j < l.joints; ++j) {
    l.lower[j] = config.joints[j].lower;
    l.upper[j] = config.joints[j].upper;
    l.velocity[j] = config.joints[j].velocity_limit;
    l.acceleration[j] = config.joints[j].acceleration_limit;
  }
  return l;
}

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
      return at + "time_from_start " + num(r.value) + " s is not after the previous waypoint's " +
             num(r.limit) + " s";
    case Rejection::Rule::kFirstTimeNotPositive:
      return at + "time_from_start " + num(r.value) + " s must be greater than 0";
    case Rejection::Rule::kBelowLowerLimit:
      return at + joint + " " + num(r.value) + " rad is below lower limit " + num(r.limit) + " rad";
    case Rejection::Rule::kAboveUpperLimit:
      return at + joint + " " + num(r.value) + " rad exceeds upper limit " + num(r.limit) + " rad";
    case Rejection::Rule::kVelocityLimit:
      return at + joint + " velocity " + num(r.value) + " rad/s at t=" + num(r.time) +
             " s exceeds limit " + num(r.limit) + " rad/s";
    case Rejection::Rule::kTooLong:
      return at + "time_from_start " + num(r.value) + " s is beyond the longest trajectory, " +
             num(r.limit) + " s";
    case Rejection::Rule::kFinalNotAtRest:
      return at + "the last waypoint must be at rest, but " + joint + " has " +
             field_name(r.field) + " " + num(r.value) +
             (r.field == Rejection::Field::kAcceleration ? " rad/s^2" : " rad/s");
    case Rejection::Rule::kAccelerationLimit:
      return at + joint + " acceleration " + num(r.value) + " rad/s^2 at t=" + num(r.time) +
             " s exceeds limit " + num(r.limit) + " rad/s^2";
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
    if (!finite(w.time)) {
      Rejection r{Rejection::Rule::kNotFinite, k, 0, w.time};
      r.field = Rejection::Field::kTime;
      return r;
    }
    if (w.time > kMaxDuration) return {Rejection::Rule::kTooLong, k, 0, w.time, kMaxDuration};
    if (k == 0 && w.time <= 0) return {Rejection::Rule::kFirstTimeNotPositive, 0, 0, w.time};
    if (k > 0 && w.time <= t.points[k - 1].time) {
      return {Rejection::Rule::kTimeNotIncreasing, k, 0, w.time, t.points[k - 1].time};
    }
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

void TrajectoryExecutor::derive_velocity(std::size_t k, std::size_t j) noexcept {
  const Trajectory& t = trajectory_;
  if (t.interpolation == Interpolation::kCubic || t.interpolation == Interpolation::kLinear) {
    vel_[k][j] = derived_velocity(t, k, j, start_.position[j], 0.0);
    acc_[k][j] = 0;
  } else {
    vel_[k][j] = t.points[k].velocity[j];
    acc_[k][j] = t.interpolation == Interpolation::kQuintic ? t.points[k].acceleration[j] : 0.0;
  }
}

void TrajectoryExecutor::prepare() noexcept {
  active_ = false;
  const std::size_t n = std::min(trajectory_.size, kMaxWaypoints);
  for (std::size_t k = 1; k < n; ++k) {
    for (std::size_t j = 0; j < trajectory_.joints; ++j) derive_velocity(k, j);
  }
}

void TrajectoryExecutor::load(const Trajectory& t) noexcept {
  edit() = t;
  prepare();
}

namespace {

// The first violation along `p` (position) over [0, T], at the instants where the position,
// velocity or acceleration can be extreme: the ends and the sign changes of the next
// derivative. `offset`: the segment's start on the trajectory's clock.
Rejection check_extremes(const Polynomial& p, double T, bool check_acceleration,
                         std::size_t waypoint, std::size_t j, double offset,
                         const JointLimits& limits) {
  const Polynomial v = p.derivative();
  const Polynomial a = v.derivative();
  std::array<double, 17> at{};
  std::size_t n = 0;
  at[n++] = 0;
  at[n++] = T;
  // Position extremes where v changes sign, velocity extremes where a does, acceleration
  // extremes where the jerk does.
  const Polynomial jerk = a.derivative();
  for (const Polynomial* f : {&v, &a, check_acceleration ? &jerk : nullptr}) {
    if (f == nullptr) continue;
    std::array<double, 5> roots{};
    const std::size_t m = sign_changes(*f, T, roots);
    for (std::size_t i = 0; i < m; ++i) at[n++] = roots[i];
  }
  std::sort(at.begin(), at.begin() + static_cast<std::ptrdiff_t>(n));
  for (std::size_t i = 0; i < n; ++i) {
    Rejection r =
        check_sample(v(at[i]), a(at[i]), check_acceleration, waypoint, j, offset + at[i], limits);
    if (r.ok()) r = check_position(p(at[i]), waypoint, j, offset + at[i], limits);
    if (!r.ok()) return r;
  }
  return {};
}

}  // namespace

Rejection TrajectoryExecutor::check_start(std::size_t j, const JointLimits& limits) const noexcept {
  const Trajectory& t = trajectory_;
  const Waypoint& w0 = t.points[0];
  const bool quintic_shape = t.interpolation == Interpolation::kQuintic;
  // The segment from the present state to waypoint 0.
  const Polynomial first =
      quintic_shape
          ? Polynomial::quintic(start_.position[j], start_.velocity[j], start_.acceleration[j],
                                w0.position[j], vel_[0][j], acc_[0][j], w0.time)
          : Polynomial::cubic_hermite(start_.position[j], start_.velocity[j], w0.position[j],
                                      vel_[0][j], w0.time);
  Rejection bad = check_extremes(first, w0.time, true, 0, j, 0.0, limits);
  if (!bad.ok() || t.size < 2) return bad;
  // Waypoint 0 -> 1: its start velocity may come from the start state.
  const Waypoint& w1 = t.points[1];
  const double T = w1.time - w0.time;
  if (t.interpolation == Interpolation::kLinear) {
    return check_sample((w1.position[j] - w0.position[j]) / T, 0, false, 1, j, w0.time, limits);
  }
  const Polynomial second =
      quintic_shape
          ? Polynomial::quintic(w0.position[j], vel_[0][j], acc_[0][j], w1.position[j], vel_[1][j],
                                acc_[1][j], T)
          : Polynomial::cubic_hermite(w0.position[j], vel_[0][j], w1.position[j], vel_[1][j], T);
  return check_extremes(second, T, true, 1, j, w0.time, limits);
}

Rejection TrajectoryExecutor::begin(const Setpoint& from, const JointLimits& limits) noexcept {
  active_ = false;
  start_ = from;
  brake_acceleration_ = limits.acceleration;
  const Trajectory& t = trajectory_;
  if (t.size == 0 || t.size > kMaxWaypoints) return {Rejection::Rule::kEmpty};
  for (std::size_t j = 0; j < t.joints; ++j) derive_velocity(0, j);
  for (std::size_t j = 0; j < t.joints; ++j) {
    if (!t.active[j]) continue;
    const Rejection bad = check_start(j, limits);
    if (!bad.ok()) return bad;
  }
  active_ = true;
  return {};
}

double Polynomial::operator()(double t) const noexcept {
  double r = 0;
  for (int i = degree; i >= 0; --i) r = r * t + c[static_cast<std::size_t>(i)];
  return r;
}

Polynomial Polynomial::derivative() const noexcept {
  Polynomial d;
  d.degree = std::max(0, degree - 1);
  for (int i = 1; i <= degree; ++i)
    d.c[static_cast<std::size_t>(i - 1)] = i * c[static_cast<std::size_t>(i)];
  return d;
}

Polynomial Polynomial::cubic_hermite(double p0, double v0, double p1, double v1,
                                     double T) noexcept {
  const double d = p1 - p0;
  Polynomial p;
  p.degree = 3;
  p.c = {p0, v0, (3 * d - (2 * v0 + v1) * T) / (T * T), (-2 * d + (v0 + v1) * T) / (T * T * T),
         0,  0};
  return p;
}

Polynomial Polynomial::quintic(double p0, double v0, double a0, double p1, double v1, double a1,
                               double T) noexcept {
  const double T2 = T * T;
  const double d = p1 - p0;
  Polynomial p;
  p.degree = 5;
  p.c = {p0,
         v0,
         a0 / 2,
         (20 * d - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T2) / (2 * T2 * T),
         (-30 * d + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T2) / (2 * T2 * T2),
         (12 * d - 6 * (v1 + v0) * T + (a1 - a0) * T2) / (2 * T2 * T2 * T)};
  return p;
}

std::size_t sign_changes(const Polynomial& p, double T, std::array<double, 5>& out) noexcept {
  if (p.degree <= 0) return 0;
  // Between consecutive roots of the derivative the polynomial is monotone: at most one
  // sign change in each piece, found by bisection.
  std::array<double, 7> edge{};
  std::size_t edges = 0;
  edge[edges++] = 0;
  std::array<double, 5> inner{};
  const std::size_t m = p.degree > 1 ? sign_changes(p.derivative(), T, inner) : 0;
  for (std::size_t i = 0; i < m; ++i) edge[edges++] = inner[i];
  edge[edges++] = T;
  std::size_t n = 0;
  for (std::size_t i = 0; i + 1 < edges && n < out.size(); ++i) {
    double lo = edge[i];
    double hi = edge[i + 1];
    const double flo = p(lo);
    if (!(flo * p(hi) < 0)) continue;
    for (int it = 0; it < 200 && hi - lo > 1e-15 * std::max(1.0, T); ++it) {
      const double mid = 0.5 * (lo + hi);
      if ((p(mid) < 0) == (flo < 0)) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    out[n++] = 0.5 * (lo + hi);
  }
  return n;
}

double TrajectoryExecutor::duration() const noexcept {
  return trajectory_.size == 0 ? 0.0 : trajectory_.points[trajectory_.size - 1].time;
}

SegmentSample brake(double p0, double v0, double a_max, double t) noexcept {
  if (v0 == 0 || a_max <= 0) return {p0, 0, 0};
  const double stop = std::abs(v0) / a_max;
  const double dir = v0 > 0 ? 1.0 : -1.0;
  if (t >= stop) return {p0 + dir * v0 * v0 / (2 * a_max), 0, 0};
  return {p0 + v0 * t - dir * 0.5 * a_max * t * t, v0 - dir * a_max * t, -dir * a_max};
}

void TrajectoryExecutor::eval(std::size_t j, double time, double& p, double& v,
                              double& a) const noexcept {
  const Trajectory& t = trajectory_;
  if (!t.active[j]) {
    const SegmentSample s =
        brake(start_.position[j], start_.velocity[j], brake_acceleration_[j], time);
    p = s.p;
    v = s.v;
    a = s.a;
    return;
  }
  if (time <= 0) {
    p = start_.position[j];
    v = start_.velocity[j];
    a = start_.acceleration[j];
    return;
  }
  const Waypoint& last = t.points[t.size - 1];
  if (time >= last.time) {
    p = last.position[j];
    v = 0;
    a = 0;
    return;
  }
  SegmentSample s{};
  if (time <= t.points[0].time) {
    const double T = t.points[0].time;
    s = t.interpolation == Interpolation::kQuintic
            ? quintic(start_.position[j], start_.velocity[j], start_.acceleration[j],
                      t.points[0].position[j], vel_[0][j], acc_[0][j], T, time)
            : cubic_hermite(start_.position[j], start_.velocity[j], t.points[0].position[j],
                            vel_[0][j], T, time);
  } else {
    // The segment k-1 -> k holding `time`.
    const auto it = std::lower_bound(t.points.begin() + 1,
                                     t.points.begin() + static_cast<std::ptrdiff_t>(t.size), time,
                                     [](const Waypoint& w, double x) { return w.time < x; });
    const auto k = static_cast<std::size_t>(it - t.points.begin());
    const Waypoint& w0 = t.points[k - 1];
    const Waypoint& w1 = t.points[k];
    const double T = w1.time - w0.time;
    const double u = time - w0.time;
    switch (t.interpolation) {
      case Interpolation::kLinear: {
        const double slope = (w1.position[j] - w0.position[j]) / T;
        s = {w0.position[j] + slope * u, slope, 0};
        break;
      }
      case Interpolation::kQuintic:
        s = quintic(w0.position[j], vel_[k - 1][j], acc_[k - 1][j], w1.position[j], vel_[k][j],
                    acc_[k][j], T, u);
        break;
      case Interpolation::kCubic:
      case Interpolation::kCubicHermite:
        s = cubic_hermite(w0.position[j], vel_[k - 1][j], w1.position[j], vel_[k][j], T, u);
        break;
    }
  }
  p = s.p;
  v = s.v;
  a = s.a;
}

void TrajectoryExecutor::sample(double time, Setpoint& out) const noexcept {
  for (std::size_t j = 0; j < trajectory_.joints; ++j) {
    eval(j, time, out.position[j], out.velocity[j], out.acceleration[j]);
  }
}

}  // namespace armlab::controller
