// Time parameterisation of joint-space motions under the arm's velocity, acceleration and
// jerk limits. A rest-to-rest move along the straight line in joint space follows one
// jerk-limited profile s(t) (profile.hpp) shared by every joint, so the joints start and
// arrive together and the slowest joint sets the pace: the shortest time the limits allow
// for that path.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/kinematics.hpp"
#include "armlab/host/clients/controller_client.hpp"
#include "armlab/host/motion/ik.hpp"

namespace armlab::host {

struct JointMove {
  std::vector<double> from;  // [rad] one per arm joint
  std::vector<double> to;    // [rad]
};

struct TimedMove {
  double duration = 0;  // [s]
  // [s] what the full limits (no margin) allow: for a joint move the slowest joint alone;
  // for a line the same path with the same profile shape
  double lower_bound = 0;
  JointTrajectory trajectory;  // waypoints with positions and velocities (cubic Hermite)
};

class JointPlanner {
 public:
  // `limit_scale` (0..1] keeps a margin under the configured limits.
  explicit JointPlanner(const ArmConfig& config, double limit_scale = 0.9,
                        double sample_period = 0.05);

  // Throws armlab::Error naming the joint when a target is outside its limits.
  [[nodiscard]] TimedMove plan(const JointMove& move) const;

  [[nodiscard]] const std::vector<std::string>& joint_names() const noexcept { return names_; }

 private:
  std::vector<std::string> names_;
  std::vector<double> lower_, upper_, vmax_, amax_, jmax_;
  double scale_;
  double sample_period_;
};

// A straight line of the tool point at a fixed grasp pitch and roll (descents onto a block,
// lifts): inverse kinematics at steps of at most 1 mm, each solution the nearest to the
// previous one, checked for continuity; then one jerk-limited profile along the line, as
// fast as the joints' velocity, acceleration and jerk limits allow along that path (planner.cpp).
class CartesianPlanner {
 public:
  explicit CartesianPlanner(const ArmConfig& config, double limit_scale = 0.8);

  // From the arm at `start` (its tool pose must have the target's pitch and roll) to the
  // target point. Throws armlab::Error naming the step when IK fails or a joint would jump
  // (a branch change or a singularity on the way).
  [[nodiscard]] TimedMove line(const std::vector<double>& start, const IkTarget& target) const;

  // Largest change of a joint between two IK steps before the line is refused [rad].
  static constexpr double kMaxStepJump = 0.05;
  // [s] Waypoints at the profile's corners and at least this often between them.
  static constexpr double kLinePeriod = 0.01;

 private:
  ArmConfig config_;
  kin::ArmKinematics fk_;
  InverseKinematics ik_;
  std::vector<double> vmax_, amax_, jmax_;
  double scale_;
};

}  // namespace armlab::host
