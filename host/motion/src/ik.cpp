#include "armlab/host/motion/ik.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "armlab/common/error.hpp"

namespace armlab::host {

namespace {

constexpr double kTwoPi = 2.0 * kPi;
constexpr double kHalfPi = kPi / 2.0;
constexpr double kReachTolerance = 1e-12;  // [m] a stretched arm computed from FK rounds over
constexpr double kLimitTolerance = 1e-9;   // [rad] rounding at a limit; clamped back onto it
constexpr double kPitchScanStep = 0.01;    // [rad]
constexpr double kPitchResolution = 1e-4;  // [rad]

// To (-pi, pi].
double wrap(double a) noexcept {
  double w = std::remainder(a, kTwoPi);
  if (w <= -kPi) w += kTwoPi;
  return w;
}

std::string fixed(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", v);
  return buf;
}

// Wrist_rotate and the tool roll it gives at waist angle `waist`. With the cube's four-fold
// symmetry, of roll + k pi/2 the one whose wrist_rotate is inside its limits and nearest
// the current one (the requested roll when none is inside).
struct WristRoll {
  double q4;    // [rad]
  double roll;  // [rad]
};
WristRoll wrist_roll(const IkTarget& target, double waist, double current, double lower,
                     double upper) {
  WristRoll w{wrap(waist + kHalfPi - target.roll), target.roll};
  if (!target.fold_cube_symmetry) return w;
  double best = -1;
  for (int k = 0; k < 4; ++k) {
    const double roll_k = target.roll + k * kHalfPi;
    const double q4 = wrap(waist + kHalfPi - roll_k);
    if (q4 < lower - kLimitTolerance || q4 > upper + kLimitTolerance) continue;
    const double dist = std::abs(q4 - current);
    if (best < 0 || dist < best) {
      best = dist;
      w = {q4, roll_k};
    }
  }
  return w;
}

// The first joint outside its limits (beyond the rounding tolerance), if any.
std::optional<std::size_t> outside_limits(const kin::JointAngles& q,
                                          const std::array<double, kin::kArmJoints>& lower,
                                          const std::array<double, kin::kArmJoints>& upper) {
  for (std::size_t j = 0; j < kin::kArmJoints; ++j)
    if (q[j] < lower[j] - kLimitTolerance || q[j] > upper[j] + kLimitTolerance) return j;
  return std::nullopt;
}

double weighted_distance(const kin::JointAngles& q, const kin::JointAngles& current) {
  double cost = 0;
  for (std::size_t j = 0; j < kin::kArmJoints; ++j) {
    cost += InverseKinematics::kCostWeights[j] * (q[j] - current[j]) * (q[j] - current[j]);
  }
  return std::sqrt(cost);
}

// The wrist_angle axis in the waist plane, relative to the shoulder, for the forward branch:
// the tool point's radial distance r and azimuth alpha (the current waist's on the axis),
// and the axis's offsets dx, dz and distance d from the shoulder. The flipped branch (waist
// alpha + pi, planar pitch pi - pitch) mirrors dx and keeps dz, so the reach is shared.
struct WaistPlane {
  double r, alpha;   // [m], [rad]
  double dx, dz, d;  // [m]
};
WaistPlane waist_plane(const IkTarget& target, double current_waist, double shoulder_height,
                       double tool) {
  const Eigen::Vector3d& p = target.position;
  const double r = std::hypot(p.x(), p.y());
  const double alpha = r > 0 ? std::atan2(p.y(), p.x()) : wrap(current_waist);
  const double cp = std::cos(target.pitch), sp = std::sin(target.pitch);
  const double dx = r - tool * cp;
  const double dz = p.z() - shoulder_height + tool * sp;
  return {r, alpha, dx, dz, std::hypot(dx, dz)};
}

// Waist, shoulder, elbow and wrist_angle of one branch (wrist_rotate left 0): `direction`
// the shoulder-to-wrist line's elevation, `phi` = q1 + q2 + q3, c and sg the cosine and
// signed sine of gamma (the upper arm's elevation minus the forearm's, bend at home).
kin::JointAngles planar_joints(double waist, double phi, double direction, double c, double sg,
                               double upper, double forearm, double bend) {
  const double gamma = std::atan2(sg, c);
  const double e1 = direction + std::atan2(forearm * sg, upper + forearm * c);
  kin::JointAngles q{};
  q[0] = waist;
  q[1] = wrap(bend - e1);
  q[2] = wrap(gamma - bend);
  q[3] = wrap(phi - q[1] - q[2]);
  return q;
}

}  // namespace

struct InverseKinematics::Failure {
  enum class Kind { kNone, kNotFinite, kBelowBoard, kBeyondReach, kTooClose, kLimit };
  Kind kind = Kind::kNone;
  double value = 0;  // z [m], wrist distance [m] or joint angle [rad]
  double bound = 0;  // the rule's bound in the same unit
  std::size_t joint = 0;
  bool above = false;  // a limit: the upper one
  bool flipped = false, elbow_up = false;
  const InverseKinematics* ik = nullptr;

  // Candidate q has joint j outside its limits.
  static Failure limit(const InverseKinematics& k, const kin::JointAngles& q, std::size_t j,
                       bool flipped, bool elbow_up) {
    const bool above = q[j] > k.upper_limit_[j];
    return {Kind::kLimit, q[j], above ? k.upper_limit_[j] : k.lower_[j], j, above, flipped,
            elbow_up,     &k};
  }

  [[nodiscard]] std::string message() const {
    switch (kind) {
      case Kind::kNone:
        return "no failure";
      case Kind::kNotFinite:
        return "target is not finite (position, pitch or roll is NaN or infinite)";
      case Kind::kBelowBoard:
        return "below the board: z " + fixed(value) + " m (at least " + fixed(bound) + " m)";
      case Kind::kBeyondReach:
        return "beyond reach: wrist " + fixed(value) + " m from the shoulder, at most " +
               fixed(bound) + " m";
      case Kind::kTooClose:
        return "too close to the shoulder: wrist " + fixed(value) + " m from it, at least " +
               fixed(bound) + " m";
      case Kind::kLimit:
        return "no configuration inside the joint limits: " + ik->names_[joint] + " " +
               fixed(value) + " rad " + (above ? "exceeds upper limit " : "is below lower limit ") +
               fixed(bound) + " rad (" + (flipped ? "waist flipped" : "forward") + ", " +
               (elbow_up ? "elbow up" : "elbow down") + ")";
    }
    return "unknown failure";
  }
};

InverseKinematics::InverseKinematics(const ArmConfig& config) {
  const kin::ArmKinematics k(config);  // validates the chain's shape
  const auto& g = k.geometry();
  shoulder_height_ = g.shoulder_height;
  upper_ = std::hypot(g.upper_forward, g.upper_up);
  bend_ = std::atan2(g.upper_up, g.upper_forward);
  forearm_ = g.forearm;
  tool_ = g.tool;
  if (config.arm_joint_count() != kin::kArmJoints) {
    throw ConfigError("joints: inverse kinematics needs " + std::to_string(kin::kArmJoints) +
                      " arm joints, the description has " +
                      std::to_string(config.arm_joint_count()));
  }
  for (std::size_t j = 0; j < kin::kArmJoints; ++j) {
    lower_[j] = config.joints[j].lower;
    upper_limit_[j] = config.joints[j].upper;
    names_[j] = config.joints[j].name;
  }
}

bool InverseKinematics::try_solve(const IkTarget& target, const kin::JointAngles& current,
                                  IkResult& result, Failure& why) const {
  result.solutions.clear();
  result.pitch_used = target.pitch;
  result.pitch_adjusted = false;
  result.note.clear();
  why = Failure{};
  why.ik = this;
  const Eigen::Vector3d& p = target.position;
  if (!p.allFinite() || !std::isfinite(target.pitch) || !std::isfinite(target.roll)) {
    why.kind = Failure::Kind::kNotFinite;
    return false;
  }
  if (p.z() < -kBoardTolerance) {
    why = {Failure::Kind::kBelowBoard, p.z(), -kBoardTolerance, 0, false, false, false, this};
    return false;
  }

  const WaistPlane w = waist_plane(target, current[0], shoulder_height_, tool_);
  const double far = upper_ + forearm_, near = std::abs(upper_ - forearm_);
  if (w.d > far + kReachTolerance) {
    why = {Failure::Kind::kBeyondReach, w.d, far, 0, false, false, false, this};
    return false;
  }
  if (w.d < near - kReachTolerance) {
    why = {Failure::Kind::kTooClose, w.d, near, 0, false, false, false, this};
    return false;
  }
  // Law of cosines for gamma, the upper arm's elevation minus the forearm's (bend_ at home).
  const double c = std::clamp(
      (w.d * w.d - upper_ * upper_ - forearm_ * forearm_) / (2.0 * upper_ * forearm_), -1.0, 1.0);
  const double s = std::sqrt(std::max(0.0, 1.0 - c * c));

  // Flipped first so that the forward, elbow-up candidate (the usual pose) is tried last and
  // names the limit when nothing fits.
  for (const bool flipped : {true, false}) {
    const double waist = flipped ? wrap(w.alpha + kPi) : w.alpha;
    const double phi = flipped ? kPi - target.pitch : target.pitch;  // q1 + q2 + q3
    const double wx = flipped ? -w.dx : w.dx;
    const double direction = std::atan2(w.dz, wx);
    for (const bool up : {false, true}) {
      kin::JointAngles q =
          planar_joints(waist, phi, direction, c, up ? s : -s, upper_, forearm_, bend_);
      const WristRoll wr = wrist_roll(target, waist, current[4], lower_[4], upper_limit_[4]);
      q[4] = wr.q4;
      if (const std::optional<std::size_t> j = outside_limits(q, lower_, upper_limit_)) {
        why = Failure::limit(*this, q, *j, flipped, up);
        continue;
      }
      for (std::size_t j = 0; j < kin::kArmJoints; ++j)
        q[j] = std::clamp(q[j], lower_[j], upper_limit_[j]);
      result.solutions.push_back({q, up, flipped, weighted_distance(q, current), wr.roll});
    }
  }
  if (result.solutions.empty()) return false;
  std::sort(result.solutions.begin(), result.solutions.end(),
            [](const IkSolution& a, const IkSolution& b) { return a.cost < b.cost; });
  if (w.r == 0) result.note = "tool point on the waist axis: azimuth taken from the current waist";
  return true;
}

IkResult InverseKinematics::solve(const IkTarget& target, const kin::JointAngles& current) const {
  IkResult result;
  result.solutions.reserve(4);
  Failure why;
  if (!try_solve(target, current, result, why)) throw Error(why.message());
  return result;
}

IkResult InverseKinematics::solve_nearest_pitch(const IkTarget& target,
                                                const kin::JointAngles& current,
                                                double max_pitch_change) const {
  IkResult result;
  result.solutions.reserve(4);
  Failure first;
  if (try_solve(target, current, result, first)) return result;
  if (first.kind == Failure::Kind::kNotFinite || first.kind == Failure::Kind::kBelowBoard ||
      !(max_pitch_change > 0)) {
    throw Error(first.message());
  }
  // Of the two directions at the same distance, the one toward horizontal comes first.
  const double toward = target.pitch > 0 ? -1.0 : 1.0;
  IkTarget t = target;
  Failure why;
  double previous = 0;
  for (int k = 1;; ++k) {
    const double delta = std::min(k * kPitchScanStep, max_pitch_change);
    for (const double sign : {toward, -toward}) {
      t.pitch = target.pitch + sign * delta;
      if (!try_solve(t, current, result, why)) continue;
      // Narrow down between the last pitch without a solution and this one.
      double lo = previous, hi = delta;
      IkResult best = result;
      while (hi - lo > kPitchResolution) {
        const double mid = 0.5 * (lo + hi);
        t.pitch = target.pitch + sign * mid;
        if (try_solve(t, current, result, why)) {
          hi = mid;
          best = result;
        } else {
          lo = mid;
        }
      }
      best.pitch_used = target.pitch + sign * hi;
      best.pitch_adjusted = true;
      const bool to_horizontal = std::abs(best.pitch_used) < std::abs(target.pitch);
      best.note = "pitch " + fixed(target.pitch) + " rad has no solution (" + first.message() +
                  "); using " + fixed(best.pitch_used) + " rad, " + fixed(hi) + " rad " +
                  (to_horizontal ? "toward" : "away from") + " horizontal";
      return best;
    }
    if (delta >= max_pitch_change) break;
    previous = delta;
  }
  throw Error(first.message() + " (and at every pitch within " + fixed(max_pitch_change) +
              " rad of " + fixed(target.pitch) + " rad)");
}

}  // namespace armlab::host
