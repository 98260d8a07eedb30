// The arm description (config/rx200.yaml) shared by controller, emulator and host.
//
// load_arm_config() reads and validates the file; every problem is a ConfigError naming the
// field path and the offending value, e.g. "servos[2].model: 'XM999' is not a known servo
// model (known: XM430-W350, XL430-W250)".
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "armlab/dxl/control_table.hpp"

namespace armlab {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kCountsPerRev = 4096.0;
inline constexpr double kRadPerCount = 2.0 * kPi / kCountsPerRev;
inline constexpr std::int32_t kCenterCount = 2048;                               // 0 rad
inline constexpr double kRadPerSecPerVelocityUnit = 0.229 * 2.0 * kPi / 60.0;    // 0.229 rpm
inline constexpr double kRadPerSec2PerAccelUnit = 214.577 * 2.0 * kPi / 3600.0;  // rev/min^2

struct ServoConfig {
  std::uint8_t id = 0;
  std::string name;   // e.g. "shoulder_shadow"
  std::string joint;  // the joint it drives
  const dxl::ModelInfo* model = nullptr;
  std::uint8_t drive_mode = 0;      // Drive Mode register
  std::uint8_t secondary_id = 255;  // 255 = none
  dxl::OperatingMode operating_mode = dxl::OperatingMode::kPosition;

  [[nodiscard]] bool reverse() const noexcept { return (drive_mode & dxl::kDriveModeReverse) != 0; }
};

struct JointConfig {
  std::string name;
  double lower = 0;                     // [rad]
  double upper = 0;                     // [rad]
  double velocity_limit = 0;            // [rad/s]
  double acceleration_limit = 0;        // [rad/s^2]
  double jerk_limit = 0;                // [rad/s^3] what planners aim for (not enforced)
  int direction = 1;                    // +1 or -1
  double zero_offset = 0;               // [rad]
  std::vector<std::uint8_t> servo_ids;  // driving servo first, then followers

  // counts <-> rad for this joint's servos (Present/Goal Position in the servo's own frame).
  [[nodiscard]] double to_radians(std::int32_t counts) const noexcept {
    return direction * (counts - kCenterCount) * kRadPerCount + zero_offset;
  }
  [[nodiscard]] double to_counts(double radians) const noexcept {
    return (radians - zero_offset) / (direction * kRadPerCount) + kCenterCount;
  }
};

struct BusConfig {
  std::uint32_t baud_rate = 1000000;   // [bit/s]
  std::uint8_t return_delay_time = 0;  // [2 us]
  std::uint32_t velocity_limit = 131;  // [0.229 rpm]
};

struct GripperConfig {
  std::string joint;
  double horn_radius = 0;      // [m]
  double arm_length = 0;       // [m]
  double finger_min = 0;       // [m]
  double finger_max = 0;       // [m]
  double pad_thickness = 0;    // [m] the pads on the fingers' inner faces (optional)
  std::int32_t open_pwm = 0;   // [0.113 %]
  std::int32_t close_pwm = 0;  // [0.113 %]
};

struct JointOrigin {
  std::string joint;
  std::array<double, 3> position{};  // [m] base frame at home
  std::array<double, 3> axis{};      // unit vector
};

struct KinematicsConfig {
  std::string model;       // "poe" or "dh"
  std::string tool_point;  // name of the tool point
  std::vector<JointOrigin> joint_origins;
  std::array<double, 3> home_tool_position{};  // [m]
};

struct Transform {
  std::array<double, 3> translation{};  // [m]
  std::array<double, 3> rpy{};          // [rad]
};

// The arm's links as boxes (armlab/common/arm_solids.hpp) [m]. Along a link the box runs
// between its joints (kinematics.joint_origins), past each end by an overhang; half_y is
// across the arm, half_z in the arm's plane (both at home). The fingers' boxes have their
// inner faces at the finger offset (GripperConfig). Defaults: the RX200's dimensions.
struct LinkSolidsConfig {
  double base_half_x = 0.05, base_half_y = 0.05;
  double base_top_below_shoulder = 0.039;  // the waist bearing's top under the shoulder axis
  double shoulder_half_x = 0.028, shoulder_half_y = 0.042;
  double shoulder_top_above_axis = 0.02;  // the shoulder bracket's top over its axis
  double upper_arm_overhang = 0.015, upper_arm_half_y = 0.02, upper_arm_half_z = 0.016;
  double forearm_overhang = 0.012, forearm_half_y = 0.017, forearm_half_z = 0.016;
  // The wrist_angle and wrist_rotate servos, along the forearm's axis around the wrist axis.
  double wrist_behind_axis = 0.02, wrist_past_axis = 0.065;
  double wrist_half_y = 0.017, wrist_half_z = 0.019;
  double gripper_half_y = 0.03, gripper_half_z = 0.022;  // the gripper body, up to the fingers
  double finger_length = 0.044, finger_thickness = 0.01, finger_height = 0.024;
};

enum class EmergencyStopMode : std::uint8_t { kHold, kTorqueOff };

struct ControllerConfig {
  double rate = 200;                 // [Hz]
  double watchdog_timeout = 0.5;     // [s]
  double path_tolerance = 0.15;      // [rad]
  double goal_tolerance = 0.02;      // [rad]
  double goal_time_tolerance = 1.0;  // [s]
  EmergencyStopMode emergency_stop = EmergencyStopMode::kHold;
  double read_timeout = 0.0015;  // [s]
  int fast_read_failures_to_fallback = 10;
  int read_failures_to_fault = 25;
  double read_silence_to_fault = 0.1;  // [s] and silent this long (the cycles go fast at 2 kHz)
  double gripper_effort = 0.35;        // [0..1]
};

struct ArmConfig {
  std::string name;
  std::filesystem::path source;  // file it was loaded from
  BusConfig bus;
  std::vector<ServoConfig> servos;  // bus order
  std::vector<JointConfig> joints;  // chain order, gripper last
  std::vector<double> home;         // [rad] per arm joint
  std::vector<double> sleep;        // [rad]
  GripperConfig gripper;
  KinematicsConfig kinematics;
  LinkSolidsConfig link_solids;
  Transform world_from_base;
  ControllerConfig controller;

  // Arm joints are every joint but the gripper, in chain order (the gripper is last).
  [[nodiscard]] std::size_t arm_joint_count() const noexcept { return joints.size() - 1; }

  [[nodiscard]] const ServoConfig* servo(std::uint8_t id) const noexcept;
  [[nodiscard]] const JointConfig* joint(const std::string& name) const noexcept;
  [[nodiscard]] int joint_index(const std::string& name) const noexcept;  // -1 if none

  // The gripper linkage: each finger's distance from the centre [m] (to the finger, not its
  // pad) at a gripper joint angle [rad], the slider-crank of horn_radius and arm_length
  // scaled so the joint's lower and upper limits give finger_min and finger_max; and its
  // inverse. The inner faces of the pads are pad_thickness closer to the centre.
  [[nodiscard]] double finger_offset(double gripper_angle) const noexcept;
  [[nodiscard]] double horn_for_finger(double finger_offset) const noexcept;
};

// Throws ConfigError (naming file, field and value) on any missing or invalid field.
[[nodiscard]] ArmConfig load_arm_config(const std::filesystem::path& path);
[[nodiscard]] ArmConfig parse_arm_config(const std::string& yaml_text,
                                         const std::string& source_name = "<string>");

// The config file shipped with the project (config_dir()/rx200.yaml; where that is missing
// and the armlab-controller package is installed, /etc/armlab/rx200.yaml).
[[nodiscard]] std::filesystem::path default_config_path();

}  // namespace armlab
