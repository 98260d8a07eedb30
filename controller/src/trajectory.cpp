#include "armlab/controller/trajectory.hpp"

#include <algorithm>
#include <cmath>

#include "trajectory_checks.hpp"

namespace armlab::controller {

using detail::check_position;
using detail::check_sample;
using detail::derived_velocity;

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
