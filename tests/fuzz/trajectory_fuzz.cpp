// Trajectory validation (controller/src/trajectory.cpp) on any numbers: validate_waypoints
// either refuses with a rule and names it, or the trajectory starts from a setpoint within
// the limits (or is refused there, by rule) and samples to finite setpoints that end at the
// last waypoint.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstring>

#include "armlab/controller/trajectory.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace armlab;
using namespace armlab::controller;

// A number from the input: often a plain one in a useful range, sometimes any bit pattern
// (NaN, infinities, huge and tiny values).
double number(FuzzedDataProvider& in, double lo, double hi) {
  if (in.ConsumeIntegralInRange(0, 7) == 0) {
    const auto bits = in.ConsumeIntegral<std::uint64_t>();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  return in.ConsumeFloatingPointInRange(lo, hi);
}

void fill(FuzzedDataProvider& in, Trajectory& t, const JointLimits& limits) {
  t = Trajectory{};
  t.joints = limits.joints;
  for (std::size_t j = 0; j < t.joints; ++j) t.active[j] = in.ConsumeBool();
  t.interpolation = static_cast<Interpolation>(in.ConsumeIntegralInRange(0, 3));
  t.size = in.ConsumeIntegralInRange<std::size_t>(0, 12);
  double time = 0;
  for (std::size_t k = 0; k < t.size; ++k) {
    Waypoint& w = t.points[k];
    time += number(in, -0.1, 2.0);
    w.time = time;
    for (std::size_t j = 0; j < t.joints; ++j) {
      w.position[j] = number(in, limits.lower[j] - 0.2, limits.upper[j] + 0.2);
      if (t.interpolation >= Interpolation::kCubicHermite)
        w.velocity[j] = number(in, -limits.velocity[j], limits.velocity[j]);
      if (t.interpolation == Interpolation::kQuintic)
        w.acceleration[j] = number(in, -limits.acceleration[j], limits.acceleration[j]);
    }
  }
  t.path_tolerance = in.ConsumeBool() ? in.ConsumeFloatingPointInRange(0.0, 1.0) : 0;
  t.goal_tolerance = in.ConsumeBool() ? in.ConsumeFloatingPointInRange(0.0, 1.0) : 0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  static const JointLimits limits = JointLimits::from(fuzz::arm());
  static Trajectory t;
  static TrajectoryExecutor ex;
  const double dt = in.ConsumeBool() ? 0.005 : in.ConsumeFloatingPointInRange(1e-4, 0.05);
  Setpoint from;
  for (std::size_t j = 0; j < limits.joints; ++j) {
    from.position[j] = in.ConsumeFloatingPointInRange(limits.lower[j], limits.upper[j]);
    from.velocity[j] = in.ConsumeBool() ? 0 : in.ConsumeFloatingPointInRange(-0.5, 0.5);
  }
  fill(in, t, limits);
  const Rejection r = validate_waypoints(t, limits, dt);
  const std::string why = describe(r, fuzz::arm());
  if (!r.ok()) {
    ARMLAB_FUZZ_CHECK(!why.empty(), "rule %d without words", static_cast<int>(r.rule));
    return 0;
  }
  ARMLAB_FUZZ_CHECK(t.size >= 1, "an empty trajectory passed (%zu waypoints)", t.size);
  ex.load(t);
  const Rejection start = ex.begin(from, limits);
  if (!start.ok()) {
    ARMLAB_FUZZ_CHECK(!describe(start, fuzz::arm()).empty(), "start rule %d without words",
                      static_cast<int>(start.rule));
    return 0;
  }
  const double duration = ex.duration();
  ARMLAB_FUZZ_CHECK(std::isfinite(duration) && duration >= 0, "duration %g s", duration);
  Setpoint s;
  for (int i = 0; i <= 64; ++i) {
    const double time = duration * i / 64.0;
    ex.sample(time, s);
    for (std::size_t j = 0; j < limits.joints; ++j) {
      ARMLAB_FUZZ_CHECK(std::isfinite(s.position[j]) && std::isfinite(s.velocity[j]) &&
                            std::isfinite(s.acceleration[j]),
                        "t %g s joint %zu: %g rad, %g rad/s, %g rad/s^2", time, j, s.position[j],
                        s.velocity[j], s.acceleration[j]);
    }
  }
  ex.sample(duration + 1.0, s);
  const Waypoint& last = t.points[t.size - 1];
  for (std::size_t j = 0; j < limits.joints; ++j) {
    if (!t.active[j]) continue;
    ARMLAB_FUZZ_CHECK(std::abs(s.position[j] - last.position[j]) < 1e-6 && s.velocity[j] == 0,
                      "joint %zu ends at %.9g rad (%g rad/s), last waypoint %.9g", j, s.position[j],
                      s.velocity[j], last.position[j]);
  }
  return 0;
}
