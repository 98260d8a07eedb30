#include "armlab/common/arm_config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "armlab/common/config_dir.hpp"
#include "armlab/common/error.hpp"
#include "armlab/common/yaml_reader.hpp"
#include "armlab/dxl/protocol.hpp"

namespace armlab {

namespace {

using Reader = YamlReader;

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

dxl::OperatingMode parse_mode(const Reader& r, const std::string& path, const std::string& s) {
  if (s == "position") return dxl::OperatingMode::kPosition;
  if (s == "extended_position") return dxl::OperatingMode::kExtendedPosition;
  if (s == "velocity") return dxl::OperatingMode::kVelocity;
  if (s == "pwm") return dxl::OperatingMode::kPwm;
  if (s == "current") return dxl::OperatingMode::kCurrent;
  if (s == "current_based_position") return dxl::OperatingMode::kCurrentBasedPosition;
  r.fail(path, "'" + s +
                   "' is not an operating mode (position, extended_position, velocity, pwm, "
                   "current, current_based_position)");
}

}  // namespace

namespace {
// The slider-crank: the horn's pin at angle a drives a link of length l to a finger that
// slides along the closing axis.
double crank(double r, double l, double a) {
  const double c = r * std::cos(a);
  return r * std::sin(a) + std::sqrt(l * l - c * c);
}
}  // namespace

double ArmConfig::finger_offset(double horn) const noexcept {
  const JointConfig* jc = joint(gripper.joint);
  if (jc == nullptr) return gripper.finger_max;
  const double r = gripper.horn_radius, l = gripper.arm_length;
  const double lo = crank(r, l, jc->lower), hi = crank(r, l, jc->upper);
  const double a = std::clamp(horn, jc->lower, jc->upper);
  return gripper.finger_min +
         (crank(r, l, a) - lo) / (hi - lo) * (gripper.finger_max - gripper.finger_min);
}

double ArmConfig::horn_for_finger(double offset) const noexcept {
  const JointConfig* jc = joint(gripper.joint);
  if (jc == nullptr) return 0;
  double lo = jc->lower, hi = jc->upper;  // finger_offset increases with the angle
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (finger_offset(mid) < offset ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

const ServoConfig* ArmConfig::servo(std::uint8_t id) const noexcept {
  for (const ServoConfig& s : servos) {
    if (s.id == id) return &s;
  }
  return nullptr;
}

const JointConfig* ArmConfig::joint(const std::string& joint_name) const noexcept {
  const int i = joint_index(joint_name);
  return i < 0 ? nullptr : &joints[static_cast<std::size_t>(i)];
}

int ArmConfig::joint_index(const std::string& joint_name) const noexcept {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == joint_name) return static_cast<int>(i);
  }
  return -1;
}

namespace {

// bus: baud rate, return delay, velocity limit.
void parse_bus(const Reader& r, const YAML::Node& root, ArmConfig& cfg) {
  const YAML::Node bus = r.child(root, "", "bus");
  const long long baud = r.integer(bus, "bus", "baud_rate", 1, 10000000);
  if (dxl::baud_register_from_rate(static_cast<std::uint32_t>(baud)) == 0xFF) {
    r.fail("bus.baud_rate", std::to_string(baud) +
                                " is not a Dynamixel baud rate (9600, 57600, 115200, 1000000, "
                                "2000000, 3000000, 4000000, 4500000)");
  }
  cfg.bus.baud_rate = static_cast<std::uint32_t>(baud);
  cfg.bus.return_delay_time =
      static_cast<std::uint8_t>(r.integer(bus, "bus", "return_delay_time", 0, 254));
  cfg.bus.velocity_limit =
      static_cast<std::uint32_t>(r.integer(bus, "bus", "velocity_limit", 1, 1023));
}

// joints: limits, direction and offset per joint, in chain order.
void parse_joints(const Reader& r, const YAML::Node& root, ArmConfig& cfg) {
  const YAML::Node joints = r.sequence(root, "", "joints");
  if (joints.size() == 0) r.fail("joints", "expected at least one joint");
  std::set<std::string> joint_names;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const std::string p = "joints[" + std::to_string(i) + "]";
    JointConfig j;
    j.name = r.string(joints[i], p, "name");
    if (!joint_names.insert(j.name).second) r.fail(p + ".name", "'" + j.name + "' appears twice");
    j.lower = r.number(joints[i], p, "lower");
    j.upper = r.number(joints[i], p, "upper");
    if (!(j.lower < j.upper)) {
      r.fail(p + ".upper", fmt(j.upper) + " rad must be above lower " + fmt(j.lower) + " rad");
    }
    if (j.lower < -kPi - 1e-4 || j.upper > kPi + 1e-4) {
      r.fail(p, "limits " + fmt(j.lower) + ".." + fmt(j.upper) + " rad exceed one turn (-pi..pi)");
    }
    j.velocity_limit = r.number(joints[i], p, "velocity_limit");
    if (j.velocity_limit <= 0)
      r.fail(p + ".velocity_limit", fmt(j.velocity_limit) + " rad/s must be > 0");
    j.acceleration_limit = r.number(joints[i], p, "acceleration_limit");
    if (j.acceleration_limit <= 0) {
      r.fail(p + ".acceleration_limit", fmt(j.acceleration_limit) + " rad/s^2 must be > 0");
    }
    // Optional: planners limit jerk where they can; 5x the acceleration limit per second
    // (a 0.2 s ramp to full acceleration) when the description does not say.
    j.jerk_limit = r.number_or(joints[i], p, "jerk_limit", 5 * j.acceleration_limit);
    if (j.jerk_limit <= 0) r.fail(p + ".jerk_limit", fmt(j.jerk_limit) + " rad/s^3 must be > 0");
    j.direction = static_cast<int>(r.integer(joints[i], p, "direction", -1, 1));
    if (j.direction == 0) r.fail(p + ".direction", "0 must be 1 or -1");
    j.zero_offset = r.number(joints[i], p, "zero_offset");
    cfg.joints.push_back(std::move(j));
  }
}

// servos: ids, models, modes; each joint gets its servos (driver first).
void parse_servos(const Reader& r, const YAML::Node& root, ArmConfig& cfg) {
  const YAML::Node servos = r.sequence(root, "", "servos");
  if (servos.size() == 0) r.fail("servos", "expected at least one servo");
  std::set<int> ids;
  std::set<std::string> servo_names;
  for (std::size_t i = 0; i < servos.size(); ++i) {
    const std::string p = "servos[" + std::to_string(i) + "]";
    ServoConfig s;
    s.id = static_cast<std::uint8_t>(r.integer(servos[i], p, "id", 0, dxl::kMaxId));
    if (!ids.insert(s.id).second) r.fail(p + ".id", std::to_string(s.id) + " appears twice");
    s.name = r.string(servos[i], p, "name");
    if (!servo_names.insert(s.name).second) r.fail(p + ".name", "'" + s.name + "' appears twice");
    s.joint = r.string(servos[i], p, "joint");
    const std::string model = r.string(servos[i], p, "model");
    s.model = dxl::find_model(model);
    if (s.model == nullptr) {
      std::string known;
      for (const dxl::ModelInfo& m : dxl::known_models())
        known += (known.empty() ? "" : ", ") + std::string(m.name);
      r.fail(p + ".model", "'" + model + "' is not a known servo model (known: " + known + ")");
    }
    s.drive_mode = static_cast<std::uint8_t>(r.integer(servos[i], p, "drive_mode", 0, 255));
    constexpr std::uint8_t kDriveModeBits = dxl::kDriveModeReverse |
                                            dxl::kDriveModeTimeBasedProfile |
                                            dxl::kDriveModeTorqueOnByGoalUpdate;
    if ((s.drive_mode & ~kDriveModeBits) != 0) {
      r.fail(p + ".drive_mode", std::to_string(s.drive_mode) + " sets bits other than 0, 2 and 3");
    }
    s.secondary_id = static_cast<std::uint8_t>(r.integer(servos[i], p, "secondary_id", 0, 255));
    if (s.secondary_id != 255 && (s.secondary_id > dxl::kMaxId || s.secondary_id == s.id)) {
      r.fail(p + ".secondary_id",
             std::to_string(s.secondary_id) +
                 " must be 0..252 and differ from the servo's id, or 255 for none");
    }
    s.operating_mode =
        parse_mode(r, p + ".operating_mode", r.string(servos[i], p, "operating_mode"));
    if (!s.model->has_current_sensing &&
        (s.operating_mode == dxl::OperatingMode::kCurrent ||
         s.operating_mode == dxl::OperatingMode::kCurrentBasedPosition)) {
      r.fail(p + ".operating_mode", std::string(s.model->name) + " has no current control");
    }
    const int ji = cfg.joint_index(s.joint);
    if (ji < 0) r.fail(p + ".joint", "'" + s.joint + "' is not listed under joints");
    cfg.joints[static_cast<std::size_t>(ji)].servo_ids.push_back(s.id);
    cfg.servos.push_back(std::move(s));
  }
  for (const ServoConfig& s : cfg.servos) {
    if (s.secondary_id != 255 && cfg.servo(s.secondary_id) == nullptr) {
      r.fail("servos (id " + std::to_string(s.id) + ").secondary_id",
             std::to_string(s.secondary_id) + " is not a servo on the bus");
    }
  }
  for (std::size_t i = 0; i < cfg.joints.size(); ++i) {
    if (cfg.joints[i].servo_ids.empty()) {
      r.fail("joints[" + std::to_string(i) + "]", "'" + cfg.joints[i].name + "' has no servo");
    }
  }
}

// gripper: the linkage and its PWM.
void parse_gripper(const Reader& r, const YAML::Node& root, ArmConfig& cfg) {
  const YAML::Node g = r.child(root, "", "gripper");
  cfg.gripper.joint = r.string(g, "gripper", "joint");
  if (cfg.joint_index(cfg.gripper.joint) < 0) {
    r.fail("gripper.joint", "'" + cfg.gripper.joint + "' is not listed under joints");
  }
  cfg.gripper.horn_radius = r.number(g, "gripper", "horn_radius");
  cfg.gripper.arm_length = r.number(g, "gripper", "arm_length");
  cfg.gripper.finger_min = r.number(g, "gripper", "finger_min");
  cfg.gripper.finger_max = r.number(g, "gripper", "finger_max");
  if (cfg.gripper.horn_radius <= 0 || cfg.gripper.arm_length <= cfg.gripper.horn_radius) {
    r.fail("gripper", "horn_radius must be > 0 and below arm_length (got " +
                          fmt(cfg.gripper.horn_radius) + " m, " + fmt(cfg.gripper.arm_length) +
                          " m)");
  }
  if (!(0 < cfg.gripper.finger_min && cfg.gripper.finger_min < cfg.gripper.finger_max)) {
    r.fail("gripper.finger_max", "need 0 < finger_min < finger_max (got " +
                                     fmt(cfg.gripper.finger_min) + " m, " +
                                     fmt(cfg.gripper.finger_max) + " m)");
  }
  cfg.gripper.pad_thickness = r.number_or(g, "gripper", "pad_thickness", 0.0);
  if (!(cfg.gripper.pad_thickness >= 0 && cfg.gripper.pad_thickness < cfg.gripper.finger_min)) {
    r.fail("gripper.pad_thickness", fmt(cfg.gripper.pad_thickness) +
                                        " m must be >= 0 and below finger_min " +
                                        fmt(cfg.gripper.finger_min) + " m");
  }
  cfg.gripper.open_pwm = static_cast<std::int32_t>(r.integer(g, "gripper", "open_pwm", -885, 885));
  cfg.gripper.close_pwm =
      static_cast<std::int32_t>(r.integer(g, "gripper", "close_pwm", -885, 885));
}

// poses: home and sleep over the arm joints (all but the gripper), within limits.
void parse_poses(const Reader& r, const YAML::Node& root, ArmConfig& cfg) {
  const std::size_t arm_joints = cfg.joints.size() - 1;
  const YAML::Node poses = r.child(root, "", "poses");
  for (const char* key : {"home", "sleep"}) {
    std::vector<double> q = r.numbers(poses, "poses", key);
    const std::string p = std::string("poses.") + key;
    if (q.size() != arm_joints) {
      r.fail(p, "expected " + std::to_string(arm_joints) + " joint angles, got " +
                    std::to_string(q.size()));
    }
    for (std::size_t i = 0; i < q.size(); ++i) {
      const JointConfig& j = cfg.joints[i];
      if (q[i] < j.lower || q[i] > j.upper) {
        r.fail(p + "[" + std::to_string(i) + "]", j.name + " " + fmt(q[i]) + " rad is outside " +
                                                      fmt(j.lower) + ".." + fmt(j.upper) + " rad");
      }
    }
    (std::string(key) == "home" ? cfg.home : cfg.sleep) = std::move(q);
  }
}

// kinematics: the model, joint origins and tool point; world_from_base.
void parse_kinematics(const Reader& r, const YAML::Node& root, ArmConfig& cfg) {
  const std::size_t arm_joints = cfg.joints.size() - 1;
  const YAML::Node k = r.child(root, "", "kinematics");
  cfg.kinematics.model = r.string(k, "kinematics", "model");
  if (cfg.kinematics.model != "poe" && cfg.kinematics.model != "dh") {
    r.fail("kinematics.model", "'" + cfg.kinematics.model + "' must be poe or dh");
  }
  cfg.kinematics.tool_point = r.string(k, "kinematics", "tool_point");
  const YAML::Node origins = r.sequence(k, "kinematics", "joint_origins");
  if (origins.size() != arm_joints) {
    r.fail("kinematics.joint_origins", "expected " + std::to_string(arm_joints) + " entries, got " +
                                           std::to_string(origins.size()));
  }
  for (std::size_t i = 0; i < origins.size(); ++i) {
    const std::string p = "kinematics.joint_origins[" + std::to_string(i) + "]";
    JointOrigin o;
    o.joint = r.string(origins[i], p, "joint");
    if (o.joint != cfg.joints[i].name) {
      r.fail(p + ".joint", "'" + o.joint + "' must be '" + cfg.joints[i].name + "' (chain order)");
    }
    o.position = r.vec3(origins[i], p, "position");
    o.axis = r.vec3(origins[i], p, "axis");
    const double norm =
        std::sqrt(o.axis[0] * o.axis[0] + o.axis[1] * o.axis[1] + o.axis[2] * o.axis[2]);
    if (std::abs(norm - 1.0) > 1e-6) r.fail(p + ".axis", "length " + fmt(norm) + " must be 1");
    cfg.kinematics.joint_origins.push_back(std::move(o));
  }
  cfg.kinematics.home_tool_position = r.vec3(k, "kinematics", "home_tool_position");

  const YAML::Node w = r.child(root, "", "world_from_base");
  cfg.world_from_base.translation = r.vec3(w, "world_from_base", "translation");
  cfg.world_from_base.rpy = r.vec3(w, "world_from_base", "rpy");
}

// controller: loop rate, tolerances, watchdog, emergency stop, bus failure limits.
void parse_controller(const Reader& r, const YAML::Node& root, ArmConfig& cfg) {
  const YAML::Node c = r.child(root, "", "controller");
  ControllerConfig& cc = cfg.controller;
  const auto positive = [&](const char* key, double lo, double hi) {
    const double v = r.number(c, "controller", key);
    if (!(v >= lo && v <= hi)) {
      r.fail(std::string("controller.") + key, fmt(v) + " is outside " + fmt(lo) + ".." + fmt(hi));
    }
    return v;
  };
  cc.rate = positive("rate", 1, 5000);
  cc.watchdog_timeout = positive("watchdog_timeout", 0.01, 60);
  cc.path_tolerance = positive("path_tolerance", 1e-4, 3.2);
  cc.goal_tolerance = positive("goal_tolerance", 1e-4, 3.2);
  cc.goal_time_tolerance = positive("goal_time_tolerance", 0, 60);
  const std::string estop = r.string(c, "controller", "emergency_stop");
  if (estop == "hold") {
    cc.emergency_stop = EmergencyStopMode::kHold;
  } else if (estop == "torque_off") {
    cc.emergency_stop = EmergencyStopMode::kTorqueOff;
  } else {
    r.fail("controller.emergency_stop", "'" + estop + "' must be hold or torque_off");
  }
  cc.read_timeout = positive("read_timeout", 1e-4, 1);
  cc.fast_read_failures_to_fallback =
      static_cast<int>(r.integer(c, "controller", "fast_read_failures_to_fallback", 1, 100000));
  cc.read_failures_to_fault =
      static_cast<int>(r.integer(c, "controller", "read_failures_to_fault", 1, 100000));
  if (Reader::has(c, "read_silence_to_fault"))
    cc.read_silence_to_fault = positive("read_silence_to_fault", 0, 10);
  cc.gripper_effort = positive("gripper_effort", 0.01, 1.0);
}

// link_solids (optional: the RX200's dimensions when absent).
void parse_solids(const Reader& r, const YAML::Node& root, ArmConfig& cfg) {
  if (!Reader::has(root, "link_solids")) return;
  const YAML::Node ls = r.child(root, "", "link_solids");
  LinkSolidsConfig& c = cfg.link_solids;
  const auto size = [&](const char* part, const char* key) {
    const std::string path = std::string("link_solids.") + part;
    return r.number_in(r.child(ls, "link_solids", part), path, key, 0.0, 0.5);
  };
  c.base_half_x = size("base", "half_x");
  c.base_half_y = size("base", "half_y");
  c.base_top_below_shoulder = size("base", "top_below_shoulder");
  c.shoulder_half_x = size("shoulder", "half_x");
  c.shoulder_half_y = size("shoulder", "half_y");
  c.shoulder_top_above_axis = size("shoulder", "top_above_axis");
  c.upper_arm_overhang = size("upper_arm", "overhang");
  c.upper_arm_half_y = size("upper_arm", "half_y");
  c.upper_arm_half_z = size("upper_arm", "half_z");
  c.forearm_overhang = size("forearm", "overhang");
  c.forearm_half_y = size("forearm", "half_y");
  c.forearm_half_z = size("forearm", "half_z");
  c.wrist_behind_axis = size("wrist", "behind_axis");
  c.wrist_past_axis = size("wrist", "past_axis");
  c.wrist_half_y = size("wrist", "half_y");
  c.wrist_half_z = size("wrist", "half_z");
  c.gripper_half_y = size("gripper", "half_y");
  c.gripper_half_z = size("gripper", "half_z");
  c.finger_length = size("finger", "length");
  c.finger_thickness = size("finger", "thickness");
  c.finger_height = size("finger", "height");
}

}  // namespace

ArmConfig parse_arm_config(const std::string& yaml_text, const std::string& source_name) {
  Reader r(source_name);
  const YAML::Node root = parse_yaml(yaml_text, source_name);
  if (!root.IsMap()) r.fail("(top level)", "expected a mapping");

  ArmConfig cfg;
  cfg.source = source_name;
  cfg.name = r.string(r.child(root, "", "arm"), "arm", "name");
  parse_bus(r, root, cfg);
  parse_joints(r, root, cfg);
  parse_servos(r, root, cfg);
  parse_gripper(r, root, cfg);
  parse_poses(r, root, cfg);
  parse_kinematics(r, root, cfg);
  parse_solids(r, root, cfg);
  parse_controller(r, root, cfg);
  if (cfg.joints.back().name != cfg.gripper.joint) {
    r.fail("joints", "the gripper joint '" + cfg.gripper.joint + "' must be the last joint");
  }
  return cfg;
}

ArmConfig load_arm_config(const std::filesystem::path& path) {
  return parse_arm_config(read_config_file(path, "arm description"), path.string());
}

std::filesystem::path default_config_path() {
  const std::filesystem::path shipped = config_dir() / "rx200.yaml";
  std::error_code ec;
  // The armlab-controller package's copy, where only that package is installed.
  if (!std::filesystem::exists(shipped, ec) &&
      std::filesystem::exists("/etc/armlab/rx200.yaml", ec))
    return "/etc/armlab/rx200.yaml";
  return shipped;
}

}  // namespace armlab
