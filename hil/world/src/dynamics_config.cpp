#include "armlab/hil/physics/dynamics_config.hpp"

#include <algorithm>

#include "armlab/common/error.hpp"
#include "armlab/common/yaml_reader.hpp"

namespace armlab::hil::physics {

namespace {

LinkInertial read_link(const YamlReader& r, const YAML::Node& links, const std::string& name) {
  const std::string path = "dynamics.links." + name;
  const YAML::Node n = r.child(links, "dynamics.links", name);
  LinkInertial l;
  l.name = name;
  l.mass = r.number_in(n, path, "mass", 1e-6, 100);
  l.com = r.vec3(n, path, "com");
  l.inertia = r.vec3(n, path, "inertia");
  for (std::size_t k = 0; k < 3; ++k) {
    if (!(l.inertia[k] > 0)) r.fail(YamlReader::join(path, "inertia"), "every moment must be > 0");
  }
  // A tensor's moments obey the triangle inequality, or MuJoCo refuses the body.
  const auto& i = l.inertia;
  if (i[0] + i[1] < i[2] || i[1] + i[2] < i[0] || i[0] + i[2] < i[1]) {
    r.fail(YamlReader::join(path, "inertia"), "moments break the triangle inequality");
  }
  l.products = r.vec3(n, path, "products");
  if (YamlReader::has(n, "origin")) l.origin = r.vec3(n, path, "origin");
  return l;
}

JointDynamics read_joint_dynamics(const YamlReader& r, const YAML::Node& n, const std::string& path,
                                  std::string joint) {
  JointDynamics j;
  j.joint = std::move(joint);
  j.armature = r.number_in(n, path, "armature", 0, 10);
  j.friction = r.number_in(n, path, "friction", 0, 100);
  j.damping = r.number_in(n, path, "damping", 0, 100);
  return j;
}

MotorModel read_motor(const YamlReader& r, const YAML::Node& n, const std::string& path) {
  MotorModel m;
  m.model = r.string(n, path, "model");
  m.gear_ratio = r.number_in(n, path, "gear_ratio", 1, 10000);
  m.stall_torque = r.number_in(n, path, "stall_torque", 1e-3, 1000);
  m.stall_current = r.number_in(n, path, "stall_current", 1e-3, 100);
  m.no_load_speed = r.number_in(n, path, "no_load_speed", 1e-3, 1000);
  m.overload_time = r.number_in(n, path, "overload_time", 0.001, 60);
  return m;
}

void read_joints(const YamlReader& r, const YAML::Node& dyn, DynamicsConfig& out,
                 const std::vector<std::string>& joint_names) {
  const YAML::Node joints = r.sequence(dyn, "dynamics", "joints");
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const std::string path = "dynamics.joints[" + std::to_string(i) + "]";
    const std::string name = r.string(joints[i], path, "joint");
    if (std::find(joint_names.begin(), joint_names.end(), name) == joint_names.end()) {
      r.fail(path + ".joint", "'" + name + "' is not a joint of the arm");
    }
    out.joints.push_back(read_joint_dynamics(r, joints[i], path, name));
  }
  for (const std::string& name : joint_names) {
    const bool found = std::any_of(out.joints.begin(), out.joints.end(),
                                   [&](const JointDynamics& j) { return j.joint == name; });
    if (!found) r.fail("dynamics.joints", "no entry for joint '" + name + "'");
  }
}

void read_materials(const YamlReader& r, const YAML::Node& dyn, DynamicsConfig& out) {
  const YAML::Node b = r.child(dyn, "dynamics", "blocks");
  out.blocks.density = r.number_in(b, "dynamics.blocks", "density", 10, 20000);
  out.blocks.friction = r.number_in(b, "dynamics.blocks", "friction", 0, 5);
  out.blocks.torsional = r.number_in(b, "dynamics.blocks", "torsional", 0, 1);
  out.blocks.rolling = r.number_in(b, "dynamics.blocks", "rolling", 0, 1);
  out.board_friction = r.number_in(dyn, "dynamics", "board_friction", 0, 5);
  out.pad_friction = r.number_in(dyn, "dynamics", "pad_friction", 0, 5);
}

}  // namespace

DynamicsConfig parse_dynamics(const std::string& yaml_text, const std::string& source_name,
                              const std::vector<std::string>& joint_names) {
  const YamlReader r(source_name);
  const YAML::Node root = parse_yaml(yaml_text, source_name);
  const YAML::Node dyn = r.child(root, "", "dynamics");
  DynamicsConfig out;
  out.timestep = r.number_in(dyn, "dynamics", "timestep", 1e-4, 0.01);
  out.contact_time_constant =
      r.number_in(dyn, "dynamics", "contact_time_constant", 2 * out.timestep, 0.1);
  out.contact_impedance = r.vec3(dyn, "dynamics", "contact_impedance");
  const auto& imp = out.contact_impedance;
  if (!(imp[0] > 0 && imp[0] <= imp[1] && imp[1] < 1 && imp[2] > 0)) {
    r.fail("dynamics.contact_impedance", "needs 0 < d0 <= dwidth < 1 and width > 0");
  }
  const std::string cone = r.string(dyn, "dynamics", "cone");
  if (cone != "pyramidal" && cone != "elliptic") {
    r.fail("dynamics.cone", "'" + cone + "' is not pyramidal or elliptic");
  }
  out.elliptic_cones = cone == "elliptic";
  out.impratio = r.number_in(dyn, "dynamics", "impratio", 0.01, 100);
  out.noslip_iterations = static_cast<int>(r.integer(dyn, "dynamics", "noslip_iterations", 0, 100));
  out.inertial_rpy = r.vec3(dyn, "dynamics", "inertial_rpy");
  const YAML::Node links = r.child(dyn, "dynamics", "links");
  for (const char* name : kDynamicsLinks) out.links.push_back(read_link(r, links, name));
  read_joints(r, dyn, out, joint_names);
  out.fingers =
      read_joint_dynamics(r, r.child(dyn, "dynamics", "fingers"), "dynamics.fingers", "fingers");
  const YAML::Node motors = r.sequence(dyn, "dynamics", "motors");
  for (std::size_t i = 0; i < motors.size(); ++i) {
    out.motors.push_back(read_motor(r, motors[i], "dynamics.motors[" + std::to_string(i) + "]"));
  }
  read_materials(r, dyn, out);
  return out;
}

DynamicsConfig load_dynamics(const std::filesystem::path& path,
                             const std::vector<std::string>& joint_names) {
  return parse_dynamics(read_config_file(path, "arm description"), path.filename().string(),
                        joint_names);
}

const LinkInertial& DynamicsConfig::link(const std::string& name) const {
  for (const LinkInertial& l : links) {
    if (l.name == name) return l;
  }
  throw ConfigError("dynamics.links: no link '" + name + "'");
}

const JointDynamics& DynamicsConfig::joint(const std::string& name) const {
  for (const JointDynamics& j : joints) {
    if (j.joint == name) return j;
  }
  throw ConfigError("dynamics.joints: no entry for joint '" + name + "'");
}

const MotorModel& DynamicsConfig::motor(const std::string& model) const {
  for (const MotorModel& m : motors) {
    if (m.model == model) return m;
  }
  throw ConfigError("dynamics.motors: no motor for servo model '" + model + "'");
}

}  // namespace armlab::hil::physics
