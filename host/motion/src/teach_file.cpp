#include "armlab/host/motion/teach_file.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "armlab/common/error.hpp"
#include "armlab/common/yaml_reader.hpp"

namespace armlab::host {

namespace {

// "SOURCE:LINE: " for a node (lines from 1; an empty document is line 1).
std::string where(const std::string& source, const YAML::Mark& mark) {
  return source + ":" + std::to_string(std::max(mark.line, 0) + 1) + ": ";
}

[[noreturn]] void refuse(const std::string& source, const YAML::Node& at, const std::string& what) {
  throw ConfigError(where(source, at.Mark()) + what);
}

YAML::Node load_yaml(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& ex) {
    throw ConfigError(where(source, ex.mark) + valid_utf8(ex.msg));
  }
  refuse_repeated_keys(root, source);
  return root;
}

void check_joints(const YAML::Node& root, const ArmConfig& config, const std::string& source) {
  const std::size_t n = config.arm_joint_count();
  const YAML::Node joints = root["joints"];
  if (!joints || !joints.IsSequence() || joints.size() != n)
    refuse(source, joints ? joints : root,
           "joints must list the " + std::to_string(n) + " arm joints");
  for (std::size_t j = 0; j < n; ++j) {
    const std::string name = joints[j].IsScalar() ? joints[j].Scalar() : std::string();
    if (name != config.joints[j].name)
      refuse(source, joints[j],
             "joints[" + std::to_string(j) + "] is '" + name + "', expected '" +
                 config.joints[j].name + "'");
  }
}

std::vector<double> parse_waypoint(const YAML::Node& node, const std::string& at,
                                   const ArmConfig& config, const std::string& source) {
  const std::size_t n = config.arm_joint_count();
  if (!node.IsSequence())
    refuse(source, node, at + ": waypoint: expected a list of " + std::to_string(n) + " angles");
  if (node.size() != n)
    refuse(source, node,
           at + ": " + std::to_string(node.size()) + " angles, expected " + std::to_string(n));
  std::vector<double> q(n);
  for (std::size_t j = 0; j < n; ++j) {
    const JointConfig& jc = config.joints[j];
    if (!YAML::convert<double>::decode(node[j], q[j]))
      refuse(source, node[j], at + ": " + jc.name + " '" + node[j].Scalar() + "' is not a number");
    if (!std::isfinite(q[j]) || q[j] < jc.lower || q[j] > jc.upper) {
      std::ostringstream m;
      m << at << ": " << jc.name << " " << q[j] << " rad is outside " << jc.lower << ".."
        << jc.upper << " rad";
      refuse(source, node[j], m.str());
    }
  }
  return q;
}

TeachStep parse_step(const YAML::Node& node, std::size_t index, const ArmConfig& config,
                     const std::string& source) {
  const std::string at = "steps[" + std::to_string(index) + "]";
  if (node.IsMap()) {
    if (const YAML::Node w = node["waypoint"])
      return {TeachStep::Kind::kWaypoint, parse_waypoint(w, at, config, source)};
    if (const YAML::Node g = node["gripper"]) {
      const std::string event = g.IsScalar() ? g.Scalar() : std::string();
      if (event == "open") return {TeachStep::Kind::kOpen, {}};
      if (event == "close") return {TeachStep::Kind::kClose, {}};
      refuse(source, g, at + ": gripper '" + event + "' must be open or close");
    }
  }
  refuse(source, node, at + ": expected 'waypoint' or 'gripper'");
}

}  // namespace

std::string_view to_string(TeachStep::Kind kind) noexcept {
  switch (kind) {
    case TeachStep::Kind::kWaypoint:
      return "waypoint";
    case TeachStep::Kind::kOpen:
      return "open";
    case TeachStep::Kind::kClose:
      return "close";
  }
  return "unknown";
}

std::string format_teach(const ArmConfig& config, const std::vector<TeachStep>& steps) {
  YAML::Emitter e;
  e << YAML::Comment("armlab teach recording: arm joint angles [rad] and gripper events, in order");
  e << YAML::BeginMap << YAML::Key << "joints" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (std::size_t j = 0; j < config.arm_joint_count(); ++j) e << config.joints[j].name;
  e << YAML::EndSeq << YAML::Key << "steps" << YAML::Value << YAML::BeginSeq;
  for (const TeachStep& s : steps) {
    e << YAML::Flow << YAML::BeginMap;
    if (s.kind == TeachStep::Kind::kWaypoint)
      e << YAML::Key << "waypoint" << YAML::Value << YAML::Flow << s.waypoint;
    else
      e << YAML::Key << "gripper" << YAML::Value << std::string(to_string(s.kind));
    e << YAML::EndMap;
  }
  e << YAML::EndSeq << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

std::vector<TeachStep> parse_teach(const std::string& text, const ArmConfig& config,
                                   const std::string& source) {
  const YAML::Node root = load_yaml(text, source);
  if (!root.IsMap()) refuse(source, root, "expected a map of 'joints' and 'steps'");
  check_joints(root, config, source);
  const YAML::Node list = root["steps"];
  if (!list || !list.IsSequence() || list.size() == 0)
    refuse(source, list ? list : root, "steps: expected a non-empty list");
  std::vector<TeachStep> steps;
  steps.reserve(list.size());
  for (std::size_t i = 0; i < list.size(); ++i)
    steps.push_back(parse_step(list[i], i, config, source));
  return steps;
}

void save_teach(const std::string& path, const ArmConfig& config,
                const std::vector<TeachStep>& steps) {
  std::ofstream out(path);
  if (!out) throw IoError(path + ": cannot write the recording");
  out << format_teach(config, steps);
  out.flush();
  if (!out) throw IoError(path + ": cannot write the recording");
}

std::vector<TeachStep> load_teach(const std::string& path, const ArmConfig& config) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot read the recording");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_teach(text.str(), config, path);
}

}  // namespace armlab::host
