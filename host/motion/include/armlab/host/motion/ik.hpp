// Analytic inverse kinematics of the RX200 (5 DoF): a tool point, a grasp pitch and a roll
// give up to four joint configurations (waist forward or flipped, elbow up or down), each
// checked against the joint limits and ranked by distance from the current configuration.
//
// The chain (see armlab/common/kinematics.hpp): the tool orientation is
//   R = Rz(q_waist) * Ry(q_shoulder + q_elbow + q_wrist_angle) * Rx(q_wrist_rotate),
// so the tool x axis always lies in the vertical plane of the waist, and the tool point too.
//
// Grasp angles, defined from the tool pose and the tool point alone (not from the joints):
//   alpha = atan2(y, x) of the tool point: its azimuth in the base frame;
//   u     = (cos alpha, sin alpha, 0): horizontal, from the waist axis out to the point;
//   pitch = atan2(-x_tool.z, x_tool . u): the tool x axis's angle below the horizontal,
//           measured from u; 0 = horizontal pointing away from the base, pi/2 = straight
//           down, above pi/2 = down and back toward the base, negative = upward;
//   roll  : R = Rz(alpha) * Ry(pitch) * Rx(alpha + pi/2 - roll).
// Rz(alpha) * Ry(pitch) is the tool frame of the forward-reaching arm with wrist_rotate = 0;
// the tool turns from there about its own x axis by (alpha + pi/2 - roll). In joints, for
// either waist branch (forward q_waist = alpha, flipped q_waist = alpha + pi):
//   q_wrist_rotate = wrap(q_waist + pi/2 - roll).
// Pointing down (pitch = pi/2) roll is the yaw in the base frame (angle from +x toward +y)
// of the tool's +y axis, the direction along which the fingers close:
//   roll = q_waist - q_wrist_rotate + pi/2,
// so a block's yaw can be passed as the roll directly. At other pitches roll is the yaw the
// closing direction would have if the wrist pitched the tool straight down at the same
// wrist_rotate. Rolls differing by pi grip the same way; with fold_cube_symmetry, rolls
// differing by pi/2 count as the same (a cube's faces).
//
// Not real-time code: solve() allocates its result and throws armlab::Error when the target
// is out of reach. Library armlab::host (links armlab::kinematics).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/kinematics.hpp"

namespace armlab::host {

struct IkTarget {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // [m] tool point, base frame
  double pitch = 0;  // [rad] tool x axis below the horizontal; pi/2 = straight down
  double roll = 0;   // [rad] see the file comment; pointing down: the fingers' closing yaw
  // Roll modulo pi/2: of roll + k pi/2, take the one whose wrist_rotate is nearest the
  // current wrist_rotate (inside the limits).
  bool fold_cube_symmetry = false;
};

struct IkSolution {
  kin::JointAngles q{};        // [rad] waist, shoulder, elbow, wrist_angle, wrist_rotate
  bool elbow_up = true;        // the elbow above the shoulder-wrist line
  bool waist_flipped = false;  // waist = azimuth + pi, the arm reaching back over its base
  double cost = 0;             // [rad] weighted joint distance from `current` (see kCostWeights)
  double roll = 0;  // [rad] the roll achieved: the target's, or a pi/2 multiple off it when folded
};

struct IkResult {
  std::vector<IkSolution> solutions;  // inside the limits, cheapest first; never empty
  double pitch_used = 0;              // [rad]
  bool pitch_adjusted = false;        // pitch_used differs from the target's pitch
  std::string note;                   // why the pitch changed, or other remarks; often empty
};

class InverseKinematics {
 public:
  // Weights of the joint distance sqrt(sum w_j (q_j - current_j)^2): the heavier proximal
  // joints count more, so the ranking prefers moving the wrist to swinging the arm.
  static constexpr std::array<double, kin::kArmJoints> kCostWeights{2.0, 1.5, 1.0, 0.5, 0.25};
  // Targets may lie this far below the board (z = 0) [m].
  static constexpr double kBoardTolerance = 1e-3;

  // Throws ConfigError when the description is not the RX200's shape (see ArmKinematics).
  explicit InverseKinematics(const ArmConfig& config);

  // Every configuration inside the limits that puts the tool at the target. Throws
  // armlab::Error when there is none, saying why: "below the board: z -0.0100 m",
  // "beyond reach: wrist 0.5200 m from the shoulder, at most 0.4062 m", or the limit that
  // excluded the last candidate tried (the forward, elbow-up one): "no configuration inside
  // the joint limits: elbow 1.9000 rad exceeds upper limit 1.6232 rad (forward, elbow up)".
  // When the tool point is on the waist axis its azimuth is taken from current's waist.
  [[nodiscard]] IkResult solve(const IkTarget& target, const kin::JointAngles& current) const;

  // As solve(), but when the target's pitch has no solution, tries pitches up to
  // max_pitch_change [rad] away on either side (toward horizontal and beyond vertical),
  // nearest first, and returns the nearest that works (within 1e-4 rad of the boundary of
  // the reachable pitches; the scan steps 0.01 rad, so narrower windows can be missed).
  // pitch_adjusted and note say what changed. Throws solve()'s error for the requested
  // pitch when no pitch in the range works.
  [[nodiscard]] IkResult solve_nearest_pitch(const IkTarget& target,
                                             const kin::JointAngles& current,
                                             double max_pitch_change) const;

  [[nodiscard]] double max_reach() const noexcept { return upper_ + forearm_; }  // [m]

 private:
  struct Failure;  // why a target has no solution (ik.cpp)
  [[nodiscard]] bool try_solve(const IkTarget& target, const kin::JointAngles& current,
                               IkResult& result, Failure& why) const;

  double shoulder_height_;  // [m]
  double upper_;            // [m] shoulder to elbow
  double bend_;             // [rad] the upper arm's angle above the forearm's at home
  double forearm_;          // [m] elbow to wrist_angle axis
  double tool_;             // [m] wrist_angle axis to the tool point
  std::array<double, kin::kArmJoints> lower_{}, upper_limit_{};  // [rad]
  std::array<std::string, kin::kArmJoints> names_;
};

}  // namespace armlab::host
