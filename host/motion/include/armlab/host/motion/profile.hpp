// A jerk-limited rest-to-rest motion profile ("double S", seven phases) of a scalar s from 0
// to a distance L under speed, acceleration and jerk limits, as short as the limits allow:
// jerk +j, constant acceleration, jerk -j, cruise, and the mirror image to stop (Biagiotti &
// Melchiorri, Trajectory Planning for Automatic Machines and Robots, 3.4). Phases that the
// limits make empty drop out: without cruise when L is short, without constant acceleration
// when the jerk limit does not let the acceleration reach its limit.
//
// Within each phase s(t) is a cubic in time, so waypoints with positions and velocities at
// the phase corners and between them are reproduced exactly by cubic Hermite segments.
#pragma once

#include <array>

namespace armlab::host {

struct ProfileSample {
  double s = 0;    // position
  double ds = 0;   // speed
  double dds = 0;  // acceleration
  double jerk = 0;
};

class JerkLimitedProfile {
 public:
  // Throws armlab::Error unless distance >= 0 and every limit > 0 (and finite).
  JerkLimitedProfile(double distance, double v_max, double a_max, double j_max);

  [[nodiscard]] double duration() const noexcept { return total_; }
  [[nodiscard]] ProfileSample at(double t) const noexcept;
  // The phase boundaries, 0 first and duration() last (some may coincide).
  [[nodiscard]] std::array<double, 8> corners() const noexcept;
  // The largest speed and acceleration the profile reaches.
  [[nodiscard]] double peak_speed() const noexcept { return v_peak_; }
  [[nodiscard]] double peak_acceleration() const noexcept { return a_peak_; }

  // Duration alone, without building the profile.
  [[nodiscard]] static double minimum_time(double distance, double v_max, double a_max,
                                           double j_max);

 private:
  [[nodiscard]] ProfileSample accelerating(double t) const noexcept;  // t in [0, ta]
  double distance_ = 0, jerk_ = 0;
  double tj_ = 0;  // [s] each jerk phase
  double ta_ = 0;  // [s] the whole speed-up (= the whole slow-down)
  double tv_ = 0;  // [s] cruise
  double total_ = 0;
  double v_peak_ = 0, a_peak_ = 0;
};

}  // namespace armlab::host
