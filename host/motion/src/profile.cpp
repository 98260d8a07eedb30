#include "armlab/host/motion/profile.hpp"

#include <cmath>
#include <sstream>

#include "armlab/common/error.hpp"

namespace armlab::host {

JerkLimitedProfile::JerkLimitedProfile(double distance, double v_max, double a_max, double j_max)
    : distance_(distance), jerk_(j_max) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (!(std::isfinite(distance) && distance >= 0) || !positive(v_max) || !positive(a_max) ||
      !positive(j_max)) {
    std::ostringstream s;
    s << "profile: distance " << distance << " must be >= 0 and the limits (v " << v_max << ", a "
      << a_max << ", j " << j_max << ") > 0";
    throw Error(s.str());
  }
  if (distance == 0) return;
  // With cruise at v_max: the speed-up reaches a_max only when v_max j_max >= a_max^2.
  if (v_max * j_max >= a_max * a_max) {
    tj_ = a_max / j_max;
    ta_ = tj_ + v_max / a_max;
  } else {
    tj_ = std::sqrt(v_max / j_max);
    ta_ = 2 * tj_;
  }
  tv_ = distance / v_max - ta_;
  if (tv_ < 0) {  // v_max is not reached: no cruise
    tv_ = 0;
    if (distance >= 2 * a_max * a_max * a_max / (j_max * j_max)) {
      tj_ = a_max / j_max;
      ta_ = tj_ / 2 + std::sqrt(tj_ * tj_ / 4 + distance / a_max);
    } else {
      tj_ = std::cbrt(distance / (2 * j_max));
      ta_ = 2 * tj_;
    }
  }
  a_peak_ = j_max * tj_;
  v_peak_ = a_peak_ * (ta_ - tj_);
  total_ = 2 * ta_ + tv_;
}

double JerkLimitedProfile::minimum_time(double distance, double v_max, double a_max, double j_max) {
  return JerkLimitedProfile(distance, v_max, a_max, j_max).duration();
}

ProfileSample JerkLimitedProfile::accelerating(double t) const noexcept {
  const double j = jerk_, a = a_peak_, v = v_peak_;
  if (t < tj_) return {j * t * t * t / 6, j * t * t / 2, j * t, j};
  if (t < ta_ - tj_) return {a / 6 * (3 * t * t - 3 * tj_ * t + tj_ * tj_), a * (t - tj_ / 2), a, 0};
  const double r = ta_ - t;
  return {v * ta_ / 2 - v * r + j * r * r * r / 6, v - j * r * r / 2, j * r, -j};
}

ProfileSample JerkLimitedProfile::at(double t) const noexcept {
  if (total_ <= 0 || t >= total_) return {distance_, 0, 0};
  if (t <= 0) return {};
  if (t < ta_) return accelerating(t);
  if (t < ta_ + tv_) return {v_peak_ * ta_ / 2 + v_peak_ * (t - ta_), v_peak_, 0, 0};
  const ProfileSample m = accelerating(total_ - t);
  return {distance_ - m.s, m.ds, -m.dds, m.jerk};
}

std::array<double, 8> JerkLimitedProfile::corners() const noexcept {
  const double t = total_;
  return {0, tj_, ta_ - tj_, ta_, ta_ + tv_, t - ta_ + tj_, t - tj_, t};
}

}  // namespace armlab::host
