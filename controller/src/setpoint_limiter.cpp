#include "armlab/controller/setpoint_limiter.hpp"

#include <algorithm>
#include <cmath>

namespace armlab::controller {

bool SetpointLimiter::limit(const Setpoint& previous, Setpoint& next, double interval,
                            Goals& goals) const noexcept {
  bool finite = true;
  for (std::size_t j = 0; j < arm_joints_; ++j) {
    finite = finite && std::isfinite(next.position[j]) && std::isfinite(next.velocity[j]) &&
             std::isfinite(next.acceleration[j]);
  }
  if (!finite) {
    next = previous;
    for (std::size_t j = 0; j < arm_joints_; ++j) next.velocity[j] = next.acceleration[j] = 0;
  }
  goals = Goals{};
  for (std::size_t j = 0; j < arm_joints_; ++j) {
    const double max_step = limits_.velocity[j] * interval;
    double p = std::clamp(next.position[j], limits_.lower[j], limits_.upper[j]);
    p = std::clamp(p, previous.position[j] - max_step, previous.position[j] + max_step);
    next.position[j] = p;
    goals[j] = goal_counts(j, p);
  }
  return finite;
}

std::int32_t SetpointLimiter::goal_counts(std::size_t joint, double position) const noexcept {
  const double counts = config_.joints[joint].to_counts(position);
  return static_cast<std::int32_t>(std::clamp(std::lround(counts), 0L, 4095L));
}

}  // namespace armlab::controller
