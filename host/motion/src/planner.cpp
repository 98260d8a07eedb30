#include "armlab/host/motion/planner.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "armlab/common/error.hpp"
#include "armlab/host/motion/profile.hpp"

namespace armlab::host {

namespace {

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// The profile's corners, and every `period` between them (at least one sample per phase).
std::vector<double> sample_times(const JerkLimitedProfile& profile, double period) {
  std::vector<double> times;
  const auto corners = profile.corners();
  for (std::size_t c = 0; c + 1 < corners.size(); ++c) {
    const double a = corners[c], b = corners[c + 1];
    if (b - a < 1e-9) continue;
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a) / period - 1e-9)));
    for (int i = 1; i <= steps; ++i) times.push_back(a + (b - a) * i / steps);
  }
  return times;
}

// A joint path sampled at uniform steps of the path parameter s in [0, 1], with each joint's
// first three derivatives d/ds at every sample (central differences, shifted inward at the
// ends). Joint j moves with
//   velocity q' s',  acceleration q' s'' + q'' s'^2,  jerk q' s''' + 3 q'' s' s'' + q''' s'^3
// (primes on q: d/ds; the line is curved in joint space).
struct PathDerivatives {
  std::vector<kin::JointAngles> d1, d2, d3;
};

PathDerivatives derivatives_along(const std::vector<kin::JointAngles>& path, std::size_t joints) {
  const std::size_t steps = path.size() - 1;
  const double ds = 1.0 / static_cast<double>(steps);
  PathDerivatives d;
  d.d1.assign(path.size(), kin::JointAngles{});
  d.d2 = d.d1;
  d.d3 = d.d1;
  const auto at = [&](std::size_t i, int k, std::size_t j) {
    return path[static_cast<std::size_t>(static_cast<long>(i) + k)][j];
  };
  for (std::size_t i = 0; i <= steps; ++i) {
    for (std::size_t j = 0; j < joints; ++j) {
      if (steps < 4) {  // too few steps for curvature: a straight path in joint space
        d.d1[i][j] = (path[steps][j] - path[0][j]);
        continue;
      }
      // Central differences inside; at the ends one-sided ones of the same order (the
      // waypoints' velocities come from these slopes and must agree with their positions,
      // and the path bends most at its ends near a singularity).
      if (i == 0)
        d.d1[i][j] = (-3 * at(0, 0, j) + 4 * at(0, 1, j) - at(0, 2, j)) / (2 * ds);
      else if (i == steps)
        d.d1[i][j] = (3 * at(i, 0, j) - 4 * at(i, -1, j) + at(i, -2, j)) / (2 * ds);
      else
        d.d1[i][j] = (at(i, 1, j) - at(i, -1, j)) / (2 * ds);
      if (i == 0)
        d.d2[i][j] =
            (2 * at(0, 0, j) - 5 * at(0, 1, j) + 4 * at(0, 2, j) - at(0, 3, j)) / (ds * ds);
      else if (i == steps)
        d.d2[i][j] =
            (2 * at(i, 0, j) - 5 * at(i, -1, j) + 4 * at(i, -2, j) - at(i, -3, j)) / (ds * ds);
      else
        d.d2[i][j] = (at(i, 1, j) - 2 * at(i, 0, j) + at(i, -1, j)) / (ds * ds);
      if (i < 2)
        d.d3[i][j] =
            (at(i, 3, j) - 3 * at(i, 2, j) + 3 * at(i, 1, j) - at(i, 0, j)) / (ds * ds * ds);
      else if (i + 2 > steps)
        d.d3[i][j] =
            (at(i, 0, j) - 3 * at(i, -1, j) + 3 * at(i, -2, j) - at(i, -3, j)) / (ds * ds * ds);
      else
        d.d3[i][j] =
            (at(i, 2, j) - 2 * at(i, 1, j) + 2 * at(i, -1, j) - at(i, -2, j)) / (2 * ds * ds * ds);
    }
  }
  return d;
}

// When the profile reaches each sample's s (s(t) is monotonic: bisection).
std::vector<double> times_at_samples(const JerkLimitedProfile& profile, std::size_t steps) {
  std::vector<double> times(steps + 1, 0.0);
  double t_prev = 0;
  for (std::size_t k = 1; k <= steps; ++k) {
    const double s = static_cast<double>(k) / static_cast<double>(steps);
    double lo = t_prev, hi = profile.duration();
    for (int it = 0; it < 60 && hi - lo > 1e-10; ++it) {
      const double mid = 0.5 * (lo + hi);
      (profile.at(mid).s < s ? lo : hi) = mid;
    }
    times[k] = t_prev = k == steps ? profile.duration() : hi;
  }
  return times;
}

// The largest share of a joint's velocity, acceleration and jerk limit that following the
// path on `profile` takes.
struct Usage {
  double v = 0, a = 0, j = 0;
};

Usage usage_along(const PathDerivatives& d, const JerkLimitedProfile& profile,
                  const std::vector<double>& vmax, const std::vector<double>& amax,
                  const std::vector<double>& jmax) {
  Usage u;
  const std::size_t steps = d.d1.size() - 1;
  // At each step's s and just before it, and at the profile's corners and every 5 ms (the
  // ends of a line take long over their last steps), derivatives interpolated there.
  std::vector<double> times = times_at_samples(profile, steps);
  const std::size_t at_steps = times.size();
  for (std::size_t i = 0; i < at_steps; ++i) times.push_back(std::max(0.0, times[i] - 1e-6));
  for (const double t : sample_times(profile, 0.005)) times.push_back(t);
  for (const double c : profile.corners()) times.push_back(std::max(0.0, c - 1e-6));
  for (const double t : times) {
    const ProfileSample p = profile.at(t);
    const double at = std::clamp(p.s, 0.0, 1.0) * static_cast<double>(steps);
    const std::size_t i0 = std::min(static_cast<std::size_t>(at), steps - 1);
    const double f = at - static_cast<double>(i0);
    for (std::size_t j = 0; j < vmax.size(); ++j) {
      const auto lerp = [&](const std::vector<kin::JointAngles>& v) {
        return v[i0][j] + f * (v[i0 + 1][j] - v[i0][j]);
      };
      const double q1 = lerp(d.d1), q2 = lerp(d.d2), q3 = lerp(d.d3);
      u.v = std::max(u.v, std::abs(q1 * p.ds) / vmax[j]);
      u.a = std::max(u.a, std::abs(q1 * p.dds + q2 * p.ds * p.ds) / amax[j]);
      const double jerk = q1 * p.jerk + 3 * q2 * p.ds * p.dds + q3 * p.ds * p.ds * p.ds;
      u.j = std::max(u.j, std::abs(jerk) / jmax[j]);
    }
  }
  return u;
}

// The uniform time stretch k that brings the worst usage to its limit: speed scales with
// 1 / k, acceleration with 1 / k^2, jerk with 1 / k^3 (k below 1: it may run faster).
double stretch_for(const Usage& u) {
  return std::max({u.v, std::sqrt(u.a), std::cbrt(u.j)});
}

// The line's profile of s. Its limits come first from each joint's distance alone (as for a
// straight move in joint space); then they are reshaped a few times by how much of each
// limit the curved path really takes, and every candidate is stretched uniformly until the
// worst joint is exactly at its limit. The shortest wins; its lower bound is the stretch
// that the unscaled limits would need.
struct LineProfile {
  double sv = 0, sa = 0, sj = 0;
  double duration = -1;  // none: no joint moves
  double lower_bound = 0;
};

LineProfile fit_line(const PathDerivatives& d, const std::vector<double>& vmax,
                     const std::vector<double>& amax, const std::vector<double>& jmax,
                     double scale) {
  double sv = 1e9, sa = 1e9, sj = 1e9;
  for (std::size_t j = 0; j < vmax.size(); ++j) {
    double most = 0;
    for (const auto& q : d.d1) most = std::max(most, std::abs(q[j]));
    if (most < 1e-12) continue;
    sv = std::min(sv, vmax[j] / most);
    sa = std::min(sa, amax[j] / most);
    sj = std::min(sj, jmax[j] / most);
  }
  LineProfile best;
  if (sv >= 1e9) return best;
  for (int round = 0; round < 4; ++round) {
    const JerkLimitedProfile trial(1.0, sv, sa, sj);
    const Usage u = usage_along(d, trial, vmax, amax, jmax);
    const double k = stretch_for(u);
    if (!std::isfinite(k) || k < 1e-9) break;
    if (best.duration < 0 || trial.duration() * k < best.duration) {
      best.sv = sv / k;
      best.sa = sa / (k * k);
      best.sj = sj / (k * k * k);
      best.duration = trial.duration() * k;
      best.lower_bound =
          trial.duration() * stretch_for(Usage{u.v * scale, u.a * scale, u.j * scale});
    }
    // The next shape: each limit of s by its own share (the terms mix, so this is a guess
    // that the stretch then makes exact).
    if (u.v > 1e-12) sv /= u.v;
    if (u.a > 1e-12) sa /= u.a;
    if (u.j > 1e-12) sj /= u.j;
  }
  return best;
}

}  // namespace

JointPlanner::JointPlanner(const ArmConfig& config, double limit_scale, double sample_period)
    : scale_(limit_scale), sample_period_(sample_period) {
  if (!(limit_scale > 0 && limit_scale <= 1))
    throw Error("planner: limit scale " + fmt(limit_scale) + " must be within (0, 1]");
  for (std::size_t j = 0; j < config.arm_joint_count(); ++j) {
    const JointConfig& jc = config.joints[j];
    names_.push_back(jc.name);
    lower_.push_back(jc.lower);
    upper_.push_back(jc.upper);
    vmax_.push_back(jc.velocity_limit * limit_scale);
    amax_.push_back(jc.acceleration_limit * limit_scale);
    jmax_.push_back(jc.jerk_limit * limit_scale);
  }
}

TimedMove JointPlanner::plan(const JointMove& move) const {
  const std::size_t n = names_.size();
  if (move.from.size() != n || move.to.size() != n) {
    throw Error("planner: expected " + std::to_string(n) + " joint angles, got " +
                std::to_string(move.to.size()));
  }
  for (std::size_t j = 0; j < n; ++j) {
    if (!std::isfinite(move.to[j]) || move.to[j] < lower_[j] || move.to[j] > upper_[j]) {
      throw Error(names_[j] + " " + fmt(move.to[j]) + " rad is outside " + fmt(lower_[j]) + ".." +
                  fmt(upper_[j]) + " rad");
    }
  }
  // The shared profile s in [0, 1]: its speed, acceleration and jerk limits are the
  // tightest of the joints' limits divided by their distances.
  double sv = 1e9, sa = 1e9, sj = 1e9, lower_bound = 0;
  for (std::size_t j = 0; j < n; ++j) {
    const double d = std::abs(move.to[j] - move.from[j]);
    if (d < 1e-12) continue;
    sv = std::min(sv, vmax_[j] / d);
    sa = std::min(sa, amax_[j] / d);
    sj = std::min(sj, jmax_[j] / d);
    lower_bound =
        std::max(lower_bound, JerkLimitedProfile::minimum_time(
                                  d, vmax_[j] / scale_, amax_[j] / scale_, jmax_[j] / scale_));
  }
  TimedMove out;
  out.trajectory.joint_names = names_;
  out.lower_bound = lower_bound;
  if (sv >= 1e9) {  // already there
    out.duration = 0;
    return out;
  }
  const JerkLimitedProfile profile(1.0, sv, sa, sj);
  out.duration = profile.duration();
  // Samples at the profile's corners and every sample period between them, with positions
  // and velocities: the controller's cubic Hermite segments then reproduce each phase (a
  // cubic in time) exactly, and none straddles a change of jerk.
  for (const double t : sample_times(profile, sample_period_)) {
    const ProfileSample p = profile.at(t);
    TrajectoryPoint w;
    w.time_from_start = t;
    for (std::size_t j = 0; j < n; ++j) {
      const double d = move.to[j] - move.from[j];
      w.positions.push_back(move.from[j] + p.s * d);
      w.velocities.push_back(t >= out.duration ? 0.0 : p.ds * d);
    }
    out.trajectory.points.push_back(std::move(w));
  }
  // Exactly at rest at the goal.
  TrajectoryPoint& last = out.trajectory.points.back();
  last.positions = move.to;
  std::fill(last.velocities.begin(), last.velocities.end(), 0.0);
  return out;
}

CartesianPlanner::CartesianPlanner(const ArmConfig& config, double limit_scale)
    : config_(config), fk_(config), ik_(config), scale_(limit_scale) {
  if (!(limit_scale > 0 && limit_scale <= 1))
    throw Error("planner: limit scale " + fmt(limit_scale) + " must be within (0, 1]");
  for (std::size_t j = 0; j < config.arm_joint_count(); ++j) {
    vmax_.push_back(config.joints[j].velocity_limit * limit_scale);
    amax_.push_back(config.joints[j].acceleration_limit * limit_scale);
    jmax_.push_back(config.joints[j].jerk_limit * limit_scale);
  }
}

namespace {

// Joint positions along the straight line from `from` to target.position in `steps` equal
// steps (base frame), starting at q0, each IK solution nearest the previous one; throws when
// IK fails or a joint would jump more than kMaxStepJump.
std::vector<kin::JointAngles> line_path(const InverseKinematics& ik, const ArmConfig& config,
                                        const kin::JointAngles& q0, const Eigen::Vector3d& from,
                                        const IkTarget& target, int steps) {
  const std::size_t n = config.arm_joint_count();
  const Eigen::Vector3d to = target.position;
  std::vector<kin::JointAngles> path{q0};
  for (int k = 1; k <= steps; ++k) {
    IkTarget t = target;
    t.position = from + (to - from) * (static_cast<double>(k) / steps);
    IkResult r;
    try {
      r = ik.solve(t, path.back());
    } catch (const Error& e) {
      throw Error("line: step " + std::to_string(k) + " of " + std::to_string(steps) + ": " +
                  e.what());
    }
    const kin::JointAngles& q = r.solutions.front().q;
    for (std::size_t j = 0; j < n; ++j) {
      if (std::abs(q[j] - path.back()[j]) > CartesianPlanner::kMaxStepJump) {
        throw Error("line: " + config.joints[j].name + " would jump " + fmt(q[j] - path.back()[j]) +
                    " rad at step " + std::to_string(k) + " of " + std::to_string(steps) +
                    " (a branch change or a singularity on the way; the start pose must have the "
                    "target's pitch and roll)");
      }
    }
    path.push_back(q);
  }
  return path;
}

// The waypoint at time t (profile sample p) of a line's IK path: its joints interpolated at
// p.s by the cubic Hermite piece over the 1 mm step there (with the steps' slopes d.d1), its
// velocities that piece's slope times ds/dt (zero from `duration` on).
TrajectoryPoint path_waypoint(const std::vector<kin::JointAngles>& path, const PathDerivatives& d,
                              std::size_t n, double t, const ProfileSample& p, double duration) {
  const auto steps = static_cast<int>(path.size() - 1);
  const double at = std::clamp(p.s, 0.0, 1.0) * steps;
  const std::size_t i0 = std::min(static_cast<std::size_t>(at), path.size() - 2);
  const double f = at - static_cast<double>(i0), h = 1.0 / steps;
  const double h00 = (2 * f - 3) * f * f + 1, h10 = ((f - 2) * f + 1) * f,
               h01 = (3 - 2 * f) * f * f, h11 = (f - 1) * f * f;
  const double g00 = 6 * f * (f - 1), g10 = (3 * f - 4) * f + 1, g11 = (3 * f - 2) * f;
  TrajectoryPoint w;
  w.time_from_start = t;
  for (std::size_t j = 0; j < n; ++j) {
    const double p0 = path[i0][j], p1 = path[i0 + 1][j];
    const double m0 = d.d1[i0][j] * h, m1 = d.d1[i0 + 1][j] * h;
    w.positions.push_back(h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1);
    const double slope = (g00 * (p0 - p1) + g10 * m0 + g11 * m1) / h;
    w.velocities.push_back(t >= duration ? 0.0 : slope * p.ds);
  }
  return w;
}

}  // namespace

TimedMove CartesianPlanner::line(const std::vector<double>& start, const IkTarget& target) const {
  const std::size_t n = vmax_.size();
  if (start.size() != n)
    throw Error("line: expected " + std::to_string(n) + " joint angles to start from");
  kin::JointAngles q0{};
  for (std::size_t j = 0; j < n; ++j) q0[j] = start[j];
  const Eigen::Vector3d from = fk_.fk(q0).translation();
  const double length = (target.position - from).norm();
  TimedMove out;
  out.trajectory.joint_names.clear();
  for (std::size_t j = 0; j < n; ++j) out.trajectory.joint_names.push_back(config_.joints[j].name);
  if (length < 1e-6) return out;
  const int steps = std::clamp(static_cast<int>(std::ceil(length / 1e-3)), 1, 500);
  const std::vector<kin::JointAngles> path = line_path(ik_, config_, q0, from, target, steps);
  const PathDerivatives d = derivatives_along(path, n);
  const LineProfile fit = fit_line(d, vmax_, amax_, jmax_, scale_);
  if (fit.duration < 0) return out;  // no joint moves
  const JerkLimitedProfile profile(1.0, fit.sv, fit.sa, fit.sj);
  out.duration = profile.duration();
  out.lower_bound = fit.lower_bound;
  // Waypoints at the profile's corners and every kLinePeriod between them (at most about
  // 400): within a phase s(t) is a cubic, so the controller's cubic Hermite segments follow
  // the profile, and none straddles a change of jerk. Each waypoint's joints come from the
  // IK path interpolated at its s by cubic Hermite pieces over the 1 mm steps (with the
  // steps' slopes), its velocities from that same piece's slope times ds/dt: positions and
  // velocities of one smooth curve, which the controller's segments between waypoints
  // follow (a slope taken apart from the positions puts a step in acceleration there).
  const double period = std::max(kLinePeriod, out.duration / 400.0);
  for (const double t : sample_times(profile, period))
    out.trajectory.points.push_back(path_waypoint(path, d, n, t, profile.at(t), out.duration));
  // Exactly at rest at the line's end.
  TrajectoryPoint& last = out.trajectory.points.back();
  for (std::size_t j = 0; j < n; ++j) last.positions[j] = path.back()[j];
  std::fill(last.velocities.begin(), last.velocities.end(), 0.0);
  return out;
}

}  // namespace armlab::host
