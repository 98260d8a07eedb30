// Joint trajectories as the controller executes them. Pure, fixed capacity, no allocation:
// the loop samples a trajectory every cycle.
//
// Semantics (also in the README):
// - Waypoints carry positions; velocities and accelerations are optional, all or none.
//   Interpolation between waypoints: positions only -> linear (velocity steps at the
//   waypoints) or cubic (C1; interior velocities from the neighbours, 0 at a turning
//   point, 0 at the last waypoint); with velocities -> cubic Hermite; with accelerations ->
//   quintic (C2).
// - A trajectory starts from the present commanded state (position, velocity,
//   acceleration) at the time it is accepted: the segment to the first waypoint is a cubic
//   Hermite (quintic when accelerations are given) from that state, so a replacement never
//   jumps in position or velocity. The first waypoint's time_from_start must be > 0.
// - The trajectory ends at rest (given velocities and accelerations at the last waypoint
//   must be 0) and then holds the last waypoint. Joints it does not name brake to rest
//   within their acceleration limit and hold there.
// - Validation happens before acceptance: a rejected trajectory changes nothing.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "armlab/common/arm_config.hpp"

namespace armlab::controller {

inline constexpr std::size_t kMaxJoints = 8;
inline constexpr std::size_t kMaxWaypoints = 512;
inline constexpr double kMaxDuration = 3600.0;  // [s] longest trajectory accepted
// [s] shortest time between waypoints (and from the start to the first): a shorter segment
// asks for velocities no joint has, and divides by next to nothing.
inline constexpr double kMinSegment = 1e-4;
// [rad] largest path or goal tolerance a trajectory may ask for: more than this switches the
// aborts off in effect (the controller's defaults come from the arm description).
inline constexpr double kMaxTolerance = 0.5;
inline constexpr double kMaxGoalTimeTolerance = 60.0;  // [s] largest goal_time_tolerance

using JointVector = std::array<double, kMaxJoints>;

enum class Interpolation : std::uint8_t { kLinear, kCubic, kCubicHermite, kQuintic };

struct Waypoint {
  double time = 0;  // [s] from the trajectory's start
  JointVector position{};
  JointVector velocity{};
  JointVector acceleration{};
};

// A trajectory over the controller's arm joints (index = joint index in the arm
// description). Joints with active[j] false hold.
struct Trajectory {
  std::uint64_t id = 0;
  std::size_t joints = 0;  // arm joints the controller has
  std::array<bool, kMaxJoints> active{};
  Interpolation interpolation = Interpolation::kCubic;
  std::size_t size = 0;
  std::array<Waypoint, kMaxWaypoints> points{};
  double path_tolerance = 0;       // [rad]
  double goal_tolerance = 0;       // [rad]
  double goal_time_tolerance = 0;  // [s]
};

// The commanded state the loop tracks.
struct Setpoint {
  JointVector position{};
  JointVector velocity{};
  JointVector acceleration{};
};

// Why a trajectory was refused, with the numbers to say it.
struct Rejection {
  enum class Rule : std::uint8_t {
    kNone,
    kEmpty,
    kTooManyWaypoints,
    kNotFinite,
    kTimeNotIncreasing,
    kFirstTimeNotPositive,
    kBelowLowerLimit,
    kAboveUpperLimit,
    kVelocityLimit,
    kAccelerationLimit,
    kFinalNotAtRest,   // the last waypoint's given velocity or acceleration is not 0
    kTooLong,          // a time_from_start beyond kMaxDuration
    kSegmentTooShort,  // waypoints (or the start and the first) closer than kMinSegment
  } rule = Rule::kNone;
  std::size_t waypoint = 0;  // index; for sampled limits the segment's end waypoint
  std::size_t joint = 0;     // joint index
  double value = 0;
  double limit = 0;
  double time = 0;  // [s] where a sampled limit was exceeded
  // The waypoint field at fault, for kNotFinite and kFinalNotAtRest (kTime: the joint is
  // not at fault).
  enum class Field : std::uint8_t {
    kPosition,
    kVelocity,
    kAcceleration,
    kTime
  } field = Field::kPosition;
  [[nodiscard]] bool ok() const noexcept { return rule == Rule::kNone; }
};

// "waypoint 3: elbow 1.92 rad exceeds upper limit 1.62 rad" (outside the loop only).
[[nodiscard]] std::string describe(const Rejection& r, const ArmConfig& config);

// Limits of the arm joints, copied from the arm description at configure time.
struct JointLimits {
  std::size_t joints = 0;
  JointVector lower{};
  JointVector upper{};
  JointVector velocity{};      // [rad/s]
  JointVector acceleration{};  // [rad/s^2]
  static JointLimits from(const ArmConfig& config);
};

// Checks what does not depend on the present state: finite numbers, times, position
// limits, given velocities/accelerations, and the sampled velocity and acceleration of
// every segment between waypoints at `dt`. Does not allocate.
[[nodiscard]] Rejection validate_waypoints(const Trajectory& t, const JointLimits& limits,
                                           double dt) noexcept;

// Samples an accepted trajectory. Two steps, so that the loop never copies or re-samples:
// outside the loop the trajectory is written into the executor (edit() or load()) and
// prepare() derives what does not depend on the state it will start from; inside the loop
// begin() fixes the segments that do (from the present setpoint to waypoint 0, and 0 -> 1
// whose waypoint-0 velocity is derived from the start for positions-only trajectories) and
// checks them in closed form, in time bounded by the joint count.
class TrajectoryExecutor {
 public:
  // The trajectory to fill in place (leaves the executor inactive); then prepare().
  [[nodiscard]] Trajectory& edit() noexcept {
    active_ = false;
    return trajectory_;
  }
  // Derived waypoint velocities from waypoint 1 on. Call after edit() and
  // validate_waypoints(), outside the loop.
  void prepare() noexcept;
  // edit() + copy + prepare(), for callers that hold a Trajectory already.
  void load(const Trajectory& t) noexcept;
  // Starts the prepared trajectory from `from`: checks the velocity, acceleration and
  // position limits over the two segments that depend on it at their true extremes (the
  // rest was checked by validate_waypoints). On rejection this executor is left inactive:
  // begin a spare executor to keep a running trajectory going.
  [[nodiscard]] Rejection begin(const Setpoint& from, const JointLimits& limits) noexcept;
  // load() + begin().
  [[nodiscard]] Rejection start(const Trajectory& t, const Setpoint& from,
                                const JointLimits& limits) noexcept {
    load(t);
    return begin(from, limits);
  }
  // The setpoint at `time` since start; after the end, the last waypoint at rest.
  void sample(double time, Setpoint& out) const noexcept;
  [[nodiscard]] double duration() const noexcept;
  [[nodiscard]] bool active() const noexcept { return active_; }
  [[nodiscard]] const Trajectory& trajectory() const noexcept { return trajectory_; }
  void clear() noexcept { active_ = false; }

 private:
  // Position, velocity, acceleration of joint j at `time` (seconds since start).
  void eval(std::size_t j, double time, double& p, double& v, double& a) const noexcept;
  void derive_velocity(std::size_t k, std::size_t j) noexcept;
  [[nodiscard]] Rejection check_start(std::size_t j, const JointLimits& limits) const noexcept;

  Trajectory trajectory_{};
  Setpoint start_{};
  JointVector brake_acceleration_{};  // joints the trajectory does not name brake to rest
  bool active_ = false;
  // Waypoint velocities and accelerations used by the interpolation (given or derived).
  std::array<JointVector, kMaxWaypoints> vel_{};
  std::array<JointVector, kMaxWaypoints> acc_{};
};

// Polynomial segments (exposed for tests): Hermite data at s = 0 and T.
struct SegmentSample {
  double p, v, a;
};
[[nodiscard]] SegmentSample cubic_hermite(double p0, double v0, double p1, double v1, double T,
                                          double t) noexcept;
// Braking from velocity v0 at a_max to rest, then holding.
[[nodiscard]] SegmentSample brake(double p0, double v0, double a_max, double t) noexcept;
[[nodiscard]] SegmentSample quintic(double p0, double v0, double a0, double p1, double v1,
                                    double a1, double T, double t) noexcept;

// A polynomial of degree <= 5 in time, c[0] + c[1] t + ... + c[5] t^5, on [0, T].
struct Polynomial {
  std::array<double, 6> c{};
  int degree = 0;
  [[nodiscard]] double operator()(double t) const noexcept;
  [[nodiscard]] Polynomial derivative() const noexcept;
  static Polynomial cubic_hermite(double p0, double v0, double p1, double v1, double T) noexcept;
  static Polynomial quintic(double p0, double v0, double a0, double p1, double v1, double a1,
                            double T) noexcept;
};
// Where `p` changes sign inside (0, T), in increasing order (bisection between the roots of
// its derivative; at most `degree` of them). Returns how many were written to `out`.
std::size_t sign_changes(const Polynomial& p, double T, std::array<double, 5>& out) noexcept;

}  // namespace armlab::controller
