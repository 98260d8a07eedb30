// The twin's MuJoCo model, generated as MJCF text from the arm description (joint origins
// and axes, limits, link solids, gripper linkage), its `dynamics:` section and a scene's
// blocks, so that no model file has to be kept in step with config/rx200.yaml by hand.
//
// What the text holds (names are how PhysicsWorld finds things again):
// - worldbody: the board as a box whose top is z = 0 (geom "board"), a floor plane 20 mm
//   below (geom "floor") for what falls off it; world frame as armlab's (scene.hpp).
// - the arm under body "base_link" at world_from_base: bodies "shoulder_link" ..
//   "gripper_link" with hinge joints named as the config's joints, each link's URDF inertial
//   (tensor turned by inertial_rpy into the link frame), armature, frictionloss and damping;
//   the collision boxes of kin::arm_solids at home, each in the frame of the link that
//   carries it; the horn (body "gripper_prop_link", hinge "gripper") and the bar.
// - fingers: bodies "left_finger" (+y of the tool) and "right_finger", slide joints of the
//   same names along the closing axis whose position is ArmConfig::finger_offset (to the
//   finger, not its pad), each held to the horn angle by a joint equality whose polynomial
//   is the config's slider-crank fitted (finger_polynomial); the finger boxes and their pads
//   (geoms "left_pad", "right_pad", pad_friction, condim 4 so a block resists twisting).
// - each block as body "block_<i>" (i its index in the list) with a free joint: a cube box, a
//   cylinder (with a massless inscribed square prism so its flat faces rest on several
//   points), a semicircle as slices of boxes, an arch as its top and legs; mass from the
//   volume at the blocks' density, their friction.
// - collision filter: arm geoms never touch each other (contype 2, conaffinity 1); blocks,
//   board and floor (contype 1, conaffinity 3) touch everything.
// - option: the dynamics' timestep, friction cone, impratio and noslip iterations, Newton
//   solver; every geom's solref/solimp from contact_time_constant and contact_impedance (the
//   shipped values keep a 20-cube tower standing); size nconmax/njmax from the block count.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/workspace.hpp"
#include "armlab/hil/physics/dynamics_config.hpp"
#include "armlab/hil/scene.hpp"

namespace armlab::hil::physics {

// finger offset [m] = c[0] + c[1] a + c[2] a^2 + c[3] a^3 + c[4] a^4 for a horn angle a [rad]
// within the gripper joint's limits: a least-squares fit of ArmConfig::finger_offset
// (MuJoCo's joint equality is a quartic). `max_error` [m]: the fit's worst residual.
struct FingerPolynomial {
  std::array<double, 5> c{};
  double max_error = 0;
  [[nodiscard]] double operator()(double a) const noexcept {
    return c[0] + a * (c[1] + a * (c[2] + a * (c[3] + a * c[4])));
  }
};
[[nodiscard]] FingerPolynomial finger_polynomial(const ArmConfig& config);

// Contact buffer sizes for `blocks` free bodies: room for a box-on-box patch of every block
// and the arm's touches, with the constraint rows pyramidal cones need.
struct ContactBuffers {
  int nconmax = 0;
  int njmax = 0;
};
[[nodiscard]] ContactBuffers contact_buffers(std::size_t blocks) noexcept;

// The whole model. Throws ConfigError when the description lacks what the model needs
// (a joint's dynamics, a link's inertial).
[[nodiscard]] std::string generate_mjcf(const ArmConfig& config, const DynamicsConfig& dynamics,
                                        const std::vector<Block>& blocks,
                                        const workspace::Board& board);

namespace detail {
// Pieces of generate_mjcf (mjcf_blocks.cpp): the board and floor, and every block's body.
[[nodiscard]] std::string board_xml(const workspace::Board& board, const DynamicsConfig& dyn);
[[nodiscard]] std::string blocks_xml(const std::vector<Block>& blocks, const DynamicsConfig& dyn);
// "x y z" of a vector, "w x y z" of a rotation's quaternion.
[[nodiscard]] std::string vec_text(const Eigen::Vector3d& v);
[[nodiscard]] std::string quat_text(const Eigen::Matrix3d& r);
}  // namespace detail

}  // namespace armlab::hil::physics
