#include "armlab/hil/physics/mjcf.hpp"

#include <Eigen/Dense>
#include <iomanip>
#include <sstream>

#include "armlab/common/arm_solids.hpp"
#include "armlab/common/error.hpp"
#include "armlab/common/kinematics.hpp"

namespace armlab::hil::physics {

namespace {

using detail::quat_text;
using detail::vec_text;

// The chain's bodies after the base, each moved by the joint of the same index.
constexpr std::array<const char*, kin::kArmJoints> kChainLinks{
    "shoulder_link", "upper_arm_link", "forearm_link", "wrist_link", "gripper_link"};
constexpr const char* kArmGeom = " contype=\"2\" conaffinity=\"1\"";

std::string num(double v) {
  std::ostringstream s;
  s << std::setprecision(10) << v;
  return s.str();
}

Eigen::Vector3d vec(const std::array<double, 3>& a) {
  return {a[0], a[1], a[2]};
}

// <inertial> of a URDF link: the tensor turned from the inertial frame into the link frame.
std::string inertial_xml(const LinkInertial& l, const DynamicsConfig& dyn, bool mirror_ixy) {
  Eigen::Matrix3d i;
  const double ixy = mirror_ixy ? -l.products[0] : l.products[0];
  i << l.inertia[0], ixy, l.products[1], ixy, l.inertia[1], l.products[2], l.products[1],
      l.products[2], l.inertia[2];
  const Eigen::Matrix3d r =
      kin::from_rpy({dyn.inertial_rpy[0], dyn.inertial_rpy[1], dyn.inertial_rpy[2]});
  const Eigen::Matrix3d li = r * i * r.transpose();
  std::ostringstream x;
  x << "<inertial pos=\"" << vec_text(vec(l.com)) << "\" mass=\"" << num(l.mass)
    << "\" fullinertia=\"" << num(li(0, 0)) << " " << num(li(1, 1)) << " " << num(li(2, 2)) << " "
    << num(li(0, 1)) << " " << num(li(0, 2)) << " " << num(li(1, 2)) << "\"/>\n";
  return x.str();
}

std::string joint_xml(const std::string& name, const char* type, const Eigen::Vector3d& axis,
                      double lower, double upper, const JointDynamics& d) {
  std::ostringstream x;
  x << "<joint name=\"" << name << "\" type=\"" << type << "\" axis=\"" << vec_text(axis)
    << "\" limited=\"true\" range=\"" << num(lower) << " " << num(upper) << "\" armature=\""
    << num(d.armature) << "\" frictionloss=\"" << num(d.friction) << "\" damping=\""
    << num(d.damping) << "\"/>\n";
  return x.str();
}

std::string box_xml(const std::string& name, const Eigen::Isometry3d& pose,
                    const Eigen::Vector3d& half, const std::string& extra) {
  std::ostringstream x;
  x << "<geom name=\"" << name << "\" type=\"box\" pos=\"" << vec_text(pose.translation())
    << "\" quat=\"" << quat_text(pose.linear()) << "\" size=\"" << vec_text(half) << "\"" << extra
    << "/>\n";
  return x.str();
}

Eigen::Isometry3d translation(const Eigen::Vector3d& t) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = t;
  return p;
}

// Everything the arm's bodies need from the description, gathered once.
struct ArmParts {
  const ArmConfig& config;
  const DynamicsConfig& dyn;
  kin::ArmKinematics kinematics;
  std::vector<kin::Solid> solids;           // at home, fingers closed onto the centre plane
  std::array<Eigen::Vector3d, 6> origin{};  // [m] base frame: the base, then each joint
};

// A finger with its pad: body, slide joint, boxes. `side` +1 for the left (+y) finger.
std::string finger_xml(const ArmParts& p, double side) {
  const char* name = side > 0 ? "left_finger" : "right_finger";
  const LinkInertial& l = p.dyn.link("finger_link");
  const Eigen::Vector3d body = p.origin[5] + vec(l.origin);
  const Eigen::Isometry3d world_body = p.kinematics.world_from_base() * translation(body);
  const kin::Solid& s = p.solids[side > 0 ? 6 : 7];
  const Eigen::Isometry3d local = world_body.inverse() * s.pose;
  const GripperConfig& g = p.config.gripper;
  std::ostringstream x;
  x << "<body name=\"" << name << "\" pos=\"" << vec_text(vec(l.origin)) << "\">\n"
    << inertial_xml(l, p.dyn, side < 0)
    << joint_xml(name, "slide", {0, side, 0}, g.finger_min, g.finger_max, p.dyn.fingers)
    << box_xml(std::string(name) + "_box", local, s.half_extents, kArmGeom);
  if (g.pad_thickness > 0) {
    const double shift = s.half_extents.y() + g.pad_thickness / 2;
    const Eigen::Isometry3d pad = local * translation({0, -side * shift, 0});
    const std::string extra = std::string(kArmGeom) + " condim=\"4\" friction=\"" +
                              num(p.dyn.pad_friction) + " 0.005 0.0001\"";
    x << box_xml(side > 0 ? "left_pad" : "right_pad", pad,
                 {s.half_extents.x(), g.pad_thickness / 2, s.half_extents.z()}, extra);
  }
  x << "</body>\n";
  return x.str();
}

// The gripper link's fixed and moving parts past the wrist_rotate joint.
std::string gripper_parts_xml(const ArmParts& p) {
  const JointConfig* gj = p.config.joint(p.config.gripper.joint);
  if (gj == nullptr)
    throw ConfigError("gripper.joint: '" + p.config.gripper.joint + "' is no joint");
  const LinkInertial& horn = p.dyn.link("gripper_prop_link");
  const LinkInertial& bar = p.dyn.link("gripper_bar_link");
  std::ostringstream x;
  x << "<body name=\"gripper_prop_link\" pos=\"" << vec_text(vec(horn.origin)) << "\">\n"
    << inertial_xml(horn, p.dyn, false)
    << joint_xml(gj->name, "hinge", {1, 0, 0}, gj->lower, gj->upper, p.dyn.joint(gj->name))
    << "</body>\n";
  x << "<body name=\"gripper_bar_link\" pos=\"" << vec_text(vec(bar.origin)) << "\">\n"
    << inertial_xml(bar, p.dyn, false) << "</body>\n";
  x << finger_xml(p, 1.0) << finger_xml(p, -1.0);
  return x.str();
}

// Body k of the chain (1..5) and, nested, the ones after it.
std::string chain_xml(const ArmParts& p, std::size_t k) {
  const std::string link = kChainLinks[k - 1];
  const JointConfig& j = p.config.joints[k - 1];
  const JointOrigin& jo = p.config.kinematics.joint_origins[k - 1];
  const Eigen::Isometry3d world_body = p.kinematics.world_from_base() * translation(p.origin[k]);
  const kin::Solid& s = p.solids[k];
  std::ostringstream x;
  x << "<body name=\"" << link << "\" pos=\"" << vec_text(p.origin[k] - p.origin[k - 1]) << "\">\n"
    << inertial_xml(p.dyn.link(link), p.dyn, false)
    << joint_xml(j.name, "hinge", vec(jo.axis), j.lower, j.upper, p.dyn.joint(j.name))
    << box_xml(link + "_box", world_body.inverse() * s.pose, s.half_extents, kArmGeom);
  x << (k < kin::kArmJoints ? chain_xml(p, k + 1) : gripper_parts_xml(p)) << "</body>\n";
  return x.str();
}

std::string arm_xml(const ArmParts& p) {
  const Eigen::Isometry3d& wb = p.kinematics.world_from_base();
  const kin::Solid& base = p.solids[0];
  std::ostringstream x;
  x << "<body name=\"base_link\" pos=\"" << vec_text(wb.translation()) << "\" quat=\""
    << quat_text(wb.linear()) << "\">\n"
    << inertial_xml(p.dyn.link("base_link"), p.dyn, false)
    << box_xml("base_link_box", wb.inverse() * base.pose, base.half_extents, kArmGeom)
    << chain_xml(p, 1) << "</body>\n";
  return x.str();
}

// The linkage stiff (twice a contact's time constant: MuJoCo's default 0.02 s let the horn
// turn onto its stop while the pads barely pressed), so the horn's torque reaches the pads;
// at the contacts' own 0.002 s the solver threw a standing tower apart within 0.4 s.
std::string equalities_xml(const ArmConfig& config, const DynamicsConfig& dyn) {
  const FingerPolynomial f = finger_polynomial(config);
  std::ostringstream c;
  for (std::size_t k = 0; k < f.c.size(); ++k) c << (k ? " " : "") << num(f.c[k]);
  std::ostringstream x;
  for (const char* finger : {"left_finger", "right_finger"}) {
    x << "<joint joint1=\"" << finger << "\" joint2=\"" << config.gripper.joint << "\" polycoef=\""
      << c.str() << "\" solref=\"" << num(2 * dyn.contact_time_constant) << " 1\" solimp=\""
      << num(dyn.contact_impedance[0]) << " " << num(dyn.contact_impedance[1]) << " "
      << num(dyn.contact_impedance[2]) << "\"/>\n";
  }
  return x.str();
}

}  // namespace

FingerPolynomial finger_polynomial(const ArmConfig& config) {
  const JointConfig* gj = config.joint(config.gripper.joint);
  if (gj == nullptr) throw ConfigError("gripper.joint: '" + config.gripper.joint + "' is no joint");
  constexpr int kSamples = 201;
  Eigen::MatrixXd a(kSamples, 5);
  Eigen::VectorXd b(kSamples);
  for (int s = 0; s < kSamples; ++s) {
    const double angle = gj->lower + (gj->upper - gj->lower) * s / (kSamples - 1);
    for (int k = 0; k < 5; ++k) a(s, k) = std::pow(angle, k);
    b(s) = config.finger_offset(angle);
  }
  const Eigen::VectorXd c = a.colPivHouseholderQr().solve(b);
  FingerPolynomial f;
  for (int k = 0; k < 5; ++k) f.c[static_cast<std::size_t>(k)] = c(k);
  f.max_error = (a * c - b).cwiseAbs().maxCoeff();
  return f;
}

ContactBuffers contact_buffers(std::size_t blocks) noexcept {
  // Up to 8 points between two boxes, a block touching about two others; the arm's links
  // and pads add some. Pyramidal cones take 2 (condim - 1) rows a contact, 6 for the pads.
  const int ncon = 100 + 24 * static_cast<int>(blocks);
  return {ncon, 6 * ncon + 100};
}

std::string generate_mjcf(const ArmConfig& config, const DynamicsConfig& dynamics,
                          const std::vector<Block>& blocks, const workspace::Board& board) {
  if (config.kinematics.joint_origins.size() < kin::kArmJoints ||
      config.joints.size() < kin::kArmJoints + 1) {
    throw ConfigError(
        "kinematics.joint_origins: the physics twin needs the 5 arm joints and "
        "the gripper");
  }
  ArmParts parts{config, dynamics, kin::ArmKinematics(config), {}, {}};
  parts.solids = kin::arm_solids(parts.kinematics, kin::JointAngles{}, 0.0);
  for (std::size_t k = 0; k < kin::kArmJoints; ++k) {
    parts.origin[k + 1] = vec(config.kinematics.joint_origins[k].position);
  }
  const ContactBuffers buffers = contact_buffers(blocks.size());
  std::ostringstream x;
  x << "<mujoco model=\"" << config.name << "\">\n"
    << "<compiler angle=\"radian\"/>\n"
    << "<option timestep=\"" << num(dynamics.timestep) << "\" cone=\""
    << (dynamics.elliptic_cones ? "elliptic" : "pyramidal") << "\" impratio=\""
    << num(dynamics.impratio) << "\" noslip_iterations=\"" << dynamics.noslip_iterations
    << "\" solver=\"Newton\" gravity=\"0 0 -9.81\"/>\n"
    << "<size nconmax=\"" << buffers.nconmax << "\" njmax=\"" << buffers.njmax << "\"/>\n"
    << "<default><geom solref=\"" << num(dynamics.contact_time_constant) << " 1\" solimp=\""
    << num(dynamics.contact_impedance[0]) << " " << num(dynamics.contact_impedance[1]) << " "
    << num(dynamics.contact_impedance[2]) << "\"/></default>\n"
    << "<worldbody>\n"
    << detail::board_xml(board, dynamics) << arm_xml(parts) << detail::blocks_xml(blocks, dynamics)
    << "</worldbody>\n<equality>\n"
    << equalities_xml(config, dynamics) << "</equality>\n</mujoco>\n";
  return x.str();
}

}  // namespace armlab::hil::physics
