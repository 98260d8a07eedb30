// Unit tests of the arm description loader: the shipped config/rx200.yaml against the
// reference table in shared/ARCHITECTURE.md, count <-> radian conversion, and the error
// messages for broken files (each made from the real file with one field changed).
#include "armlab/common/arm_config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "armlab/common/error.hpp"

namespace armlab {
namespace {

using testing::HasSubstr;

const std::filesystem::path kConfigPath = ARMLAB_SOURCE_DIR "/config/rx200.yaml";

std::string config_text() {
  std::ifstream in(kConfigPath);
  if (!in) throw std::runtime_error("cannot read " + kConfigPath.string());
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The real file with the first `from` replaced by `to`; throws if `from` is not in it, so a
// changed config file cannot silently turn a test into a no-op.
std::string replaced(std::string_view from, std::string_view to) {
  std::string text = config_text();
  const std::size_t at = text.find(from);
  if (at == std::string::npos) throw std::logic_error("not in rx200.yaml: " + std::string(from));
  text.replace(at, from.size(), to);
  return text;
}

// The real file without the line holding `needle`.
std::string without_line(std::string_view needle) {
  std::string text = config_text();
  const std::size_t at = text.find(needle);
  if (at == std::string::npos) throw std::logic_error("not in rx200.yaml: " + std::string(needle));
  const std::size_t begin = text.rfind('\n', at) + 1;
  const std::size_t end = text.find('\n', at);
  text.erase(begin, end - begin + 1);
  return text;
}

// The ConfigError message parse_arm_config gives, or a marker when none is thrown.
std::string config_error(const std::string& text) {
  try {
    (void)parse_arm_config(text, "rx200.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "<no ConfigError thrown>";
}

double deg(double rad) {
  return rad * 180.0 / kPi;
}

class Rx200Config : public testing::Test {
 protected:
  static void SetUpTestSuite() { config_ = new ArmConfig(load_arm_config(kConfigPath)); }
  static void TearDownTestSuite() {
    delete config_;
    config_ = nullptr;
  }
  static const ArmConfig& cfg() { return *config_; }

 private:
  static ArmConfig* config_;
};
ArmConfig* Rx200Config::config_ = nullptr;

TEST_F(Rx200Config, NameSourceAndBus) {
  EXPECT_EQ("rx200", cfg().name);
  EXPECT_EQ(kConfigPath, cfg().source);
  EXPECT_EQ(1000000U, cfg().bus.baud_rate);
  EXPECT_EQ(0, cfg().bus.return_delay_time);
  EXPECT_EQ(131U, cfg().bus.velocity_limit);
  EXPECT_TRUE(std::filesystem::equivalent(kConfigPath, default_config_path()))
      << default_config_path();
}

TEST_F(Rx200Config, SevenServosAsInTheReferenceTable) {
  // shared/ARCHITECTURE.md: ID, joint, servo, reverse drive mode.
  struct Row {
    std::uint8_t id;
    std::string_view name;
    std::string_view joint;
    std::string_view model;
    bool reverse;
  };
  const std::vector<Row> table{
      {1, "waist", "waist", "XL430-W250", false},
      {2, "shoulder", "shoulder", "XM430-W350", false},
      {3, "shoulder_shadow", "shoulder", "XM430-W350", true},
      {4, "elbow", "elbow", "XM430-W350", true},
      {5, "wrist_angle", "wrist_angle", "XL430-W250", true},
      {6, "wrist_rotate", "wrist_rotate", "XL430-W250", false},
      {7, "gripper", "gripper", "XL430-W250", false},
  };
  ASSERT_EQ(table.size(), cfg().servos.size());
  for (std::size_t i = 0; i < table.size(); ++i) {
    const ServoConfig& s = cfg().servos[i];
    const Row& r = table[i];
    EXPECT_EQ(r.id, s.id) << "servos[" << i << "]";
    EXPECT_EQ(r.name, s.name) << "servo " << int{r.id};
    EXPECT_EQ(r.joint, s.joint) << "servo " << int{r.id};
    ASSERT_NE(nullptr, s.model) << "servo " << int{r.id};
    EXPECT_EQ(r.model, s.model->name) << "servo " << int{r.id};
    EXPECT_EQ(r.reverse, s.reverse())
        << "servo " << int{r.id} << " drive mode " << int{s.drive_mode};
    // The vendor runs every servo with a time-based profile.
    EXPECT_NE(0, s.drive_mode & dxl::kDriveModeTimeBasedProfile) << "servo " << int{r.id};
    EXPECT_EQ(&s, cfg().servo(r.id));
    EXPECT_EQ(r.id == 7 ? dxl::OperatingMode::kPwm : dxl::OperatingMode::kPosition,
              s.operating_mode)
        << "servo " << int{r.id};
    EXPECT_EQ(r.id == 3 ? 2 : 255, s.secondary_id) << "servo " << int{r.id};
  }
  EXPECT_EQ(nullptr, cfg().servo(8));
  EXPECT_EQ(nullptr, cfg().servo(0));
}

TEST_F(Rx200Config, ShadowServoFollowsTheShoulder) {
  const ServoConfig* shadow = cfg().servo(3);
  ASSERT_NE(nullptr, shadow);
  EXPECT_EQ(2, shadow->secondary_id);
  EXPECT_TRUE(shadow->reverse());
  EXPECT_EQ("shoulder", shadow->joint);
  const JointConfig* shoulder = cfg().joint("shoulder");
  ASSERT_NE(nullptr, shoulder);
  EXPECT_EQ((std::vector<std::uint8_t>{2, 3}), shoulder->servo_ids);  // driver first
}

TEST_F(Rx200Config, JointsLimitsInChainOrder) {
  // URDF limits from shared/ARCHITECTURE.md, in degrees.
  struct Limits {
    std::string_view name;
    double lower_deg;
    double upper_deg;
  };
  const std::vector<Limits> limits{
      {"waist", -180, 180},       {"shoulder", -108, 113},     {"elbow", -108, 93},
      {"wrist_angle", -100, 123}, {"wrist_rotate", -180, 180},
  };
  ASSERT_EQ(6U, cfg().joints.size());
  for (std::size_t i = 0; i < limits.size(); ++i) {
    const JointConfig& j = cfg().joints[i];
    EXPECT_EQ(limits[i].name, j.name) << "joints[" << i << "]";
    EXPECT_NEAR(limits[i].lower_deg, deg(j.lower), 0.01)
        << j.name << " lower " << j.lower << " rad";
    EXPECT_NEAR(limits[i].upper_deg, deg(j.upper), 0.01)
        << j.name << " upper " << j.upper << " rad";
    EXPECT_EQ(1, j.direction) << j.name;
    EXPECT_DOUBLE_EQ(0.0, j.zero_offset) << j.name;
    EXPECT_NEAR(3.14, j.velocity_limit, 1e-12) << j.name;
    EXPECT_GT(j.acceleration_limit, 0.0) << j.name;
    EXPECT_EQ(static_cast<int>(i), cfg().joint_index(j.name));
  }
  EXPECT_EQ("gripper", cfg().joints.back().name);
  EXPECT_EQ((std::vector<std::uint8_t>{7}), cfg().joints.back().servo_ids);
  EXPECT_EQ(-1, cfg().joint_index("wrist_twist"));
  EXPECT_EQ(nullptr, cfg().joint("wrist_twist"));
}

TEST_F(Rx200Config, HomeAndSleepPoses) {
  EXPECT_EQ((std::vector<double>{0, 0, 0, 0, 0}), cfg().home);
  const std::vector<double> sleep{0.0, -1.80, 1.55, 0.8, 0.0};
  ASSERT_EQ(sleep.size(), cfg().sleep.size());
  for (std::size_t i = 0; i < sleep.size(); ++i) {
    EXPECT_DOUBLE_EQ(sleep[i], cfg().sleep[i]) << "sleep[" << i << "]";
    EXPECT_GE(cfg().sleep[i], cfg().joints[i].lower) << cfg().joints[i].name;
    EXPECT_LE(cfg().sleep[i], cfg().joints[i].upper) << cfg().joints[i].name;
  }
}

TEST_F(Rx200Config, GripperKinematicsAndWorldFrame) {
  EXPECT_EQ("gripper", cfg().gripper.joint);
  EXPECT_DOUBLE_EQ(0.014, cfg().gripper.horn_radius);
  EXPECT_DOUBLE_EQ(0.024, cfg().gripper.arm_length);
  EXPECT_DOUBLE_EQ(0.015, cfg().gripper.finger_min);
  EXPECT_DOUBLE_EQ(0.037, cfg().gripper.finger_max);
  EXPECT_EQ(300, cfg().gripper.open_pwm);
  EXPECT_EQ(-300, cfg().gripper.close_pwm);
  EXPECT_EQ("poe", cfg().kinematics.model);
  ASSERT_EQ(5U, cfg().kinematics.joint_origins.size());
  EXPECT_EQ("wrist_rotate", cfg().kinematics.joint_origins[4].joint);
  EXPECT_DOUBLE_EQ(0.06566, cfg().kinematics.joint_origins[0].position[2]);
  EXPECT_DOUBLE_EQ(0.408575, cfg().kinematics.home_tool_position[0]);
  EXPECT_DOUBLE_EQ(0.30457, cfg().kinematics.home_tool_position[2]);
  EXPECT_NEAR(kPi / 2, cfg().world_from_base.rpy[2], 1e-12);
}

// --- counts <-> radians ---------------------------------------------------------------------

TEST(JointConfigConversion, CenterCountIsZeroRadians) {
  JointConfig j;
  EXPECT_DOUBLE_EQ(0.0, j.to_radians(2048));
  EXPECT_DOUBLE_EQ(2048.0, j.to_counts(0.0));
  EXPECT_NEAR(kPi / 2, j.to_radians(3072), 1e-12);
  EXPECT_NEAR(-kPi / 2, j.to_radians(1024), 1e-12);
  EXPECT_NEAR(-kPi, j.to_radians(0), 1e-12);
  EXPECT_NEAR(4096.0, j.to_counts(kPi), 1e-9);
  EXPECT_NEAR(2 * kPi / 4096, j.to_radians(2049), 1e-15);  // one count
}

TEST(JointConfigConversion, RoundTripForEveryCountAndBothDirections) {
  for (const int direction : {1, -1}) {
    for (const double offset : {0.0, 0.3, -1.2}) {
      JointConfig j;
      j.direction = direction;
      j.zero_offset = offset;
      EXPECT_NEAR(offset, j.to_radians(2048), 1e-12) << "direction " << direction;
      EXPECT_NEAR(2048.0, j.to_counts(offset), 1e-9) << "direction " << direction;
      for (std::int32_t c = -4096; c <= 8192; c += 7) {
        const double q = j.to_radians(c);
        ASSERT_NEAR(static_cast<double>(c), j.to_counts(q), 1e-7)
            << "counts " << c << " direction " << direction << " offset " << offset;
      }
      // A reversed joint turns the other way for the same counts.
      EXPECT_NEAR(direction * 0.5 * kPi, j.to_radians(3072) - offset, 1e-12);
    }
  }
}

// --- error messages -----------------------------------------------------------------------------

TEST(ArmConfigErrors, TheRealFileParsesFromText) {
  // Given the unchanged text, parsing works, so each failure below is due to its one edit.
  const ArmConfig c = parse_arm_config(config_text(), "rx200.yaml");
  EXPECT_EQ(7U, c.servos.size());
  EXPECT_EQ("rx200.yaml", c.source);
}

TEST(ArmConfigErrors, MissingBaudRate) {
  EXPECT_EQ("rx200.yaml: bus.baud_rate: missing field",
            config_error(without_line("baud_rate: 1000000")));
}

TEST(ArmConfigErrors, BaudRateThatTheServosDoNotHave) {
  EXPECT_THAT(config_error(replaced("baud_rate: 1000000", "baud_rate: 1000001")),
              HasSubstr("rx200.yaml: bus.baud_rate: 1000001 is not a Dynamixel baud rate"));
  EXPECT_THAT(config_error(replaced("baud_rate: 1000000", "baud_rate: 0")),
              HasSubstr("bus.baud_rate: 0 is outside 1..10000000"));
}

TEST(ArmConfigErrors, ReadSilenceToFaultIsSecondsWithinTen) {
  EXPECT_THAT(config_error(replaced("read_silence_to_fault: 0.1", "read_silence_to_fault: -1")),
              HasSubstr("rx200.yaml: controller.read_silence_to_fault: -1 is outside 0..10"));
  // Optional: without it, 0.1 s.
  const ArmConfig c = parse_arm_config(without_line("read_silence_to_fault: 0.1"), "rx200.yaml");
  EXPECT_DOUBLE_EQ(c.controller.read_silence_to_fault, 0.1);
  EXPECT_DOUBLE_EQ(parse_arm_config(config_text(), "rx200.yaml").controller.read_silence_to_fault,
                   0.1);
}

TEST(ArmConfigErrors, UnknownModel) {
  EXPECT_EQ(
      "rx200.yaml: servos[0].model: 'XM999' is not a known servo model (known: XM430-W350, "
      "XL430-W250)",
      config_error(replaced("model: XL430-W250", "model: XM999")));
}

TEST(ArmConfigErrors, NameNotValidUtf8) {
  // A joint's name goes out in every state message, whose receiver refuses invalid UTF-8.
  EXPECT_EQ(
      "rx200.yaml: joints[2].name: 'elb\\xF4w' is not valid UTF-8 (byte 3 of the string)",
      config_error(replaced("{name: elbow,        lower:", "{name: elb\xF4w,        lower:")));
}

TEST(ArmConfigErrors, DuplicateServoId) {
  EXPECT_EQ("rx200.yaml: servos[2].id: 2 appears twice",
            config_error(replaced("{id: 3,", "{id: 2,")));
}

TEST(ArmConfigErrors, ServoIdOutOfRange) {
  EXPECT_THAT(config_error(replaced("{id: 7,", "{id: 253,")),
              HasSubstr("servos[6].id: 253 is outside 0..252"));
}

TEST(ArmConfigErrors, SecondaryIdEqualToOwnId) {
  EXPECT_THAT(config_error(replaced("secondary_id: 2,", "secondary_id: 3,")),
              HasSubstr("rx200.yaml: servos[2].secondary_id: 3 must be 0..252 and differ from the "
                        "servo's id"));
}

TEST(ArmConfigErrors, SecondaryIdNotOnTheBus) {
  EXPECT_THAT(config_error(replaced("secondary_id: 2,", "secondary_id: 9,")),
              HasSubstr("servos (id 3).secondary_id: 9 is not a servo on the bus"));
}

TEST(ArmConfigErrors, JointLowerNotBelowUpper) {
  EXPECT_EQ("rx200.yaml: joints[2].upper: -1.9 rad must be above lower -1.88496 rad",
            config_error(replaced("{name: elbow,        lower: -1.88496, upper: 1.62316",
                                  "{name: elbow,        lower: -1.88496, upper: -1.9")));
  EXPECT_EQ("rx200.yaml: joints[2].upper: -1.88496 rad must be above lower -1.88496 rad",
            config_error(replaced("{name: elbow,        lower: -1.88496, upper: 1.62316",
                                  "{name: elbow,        lower: -1.88496, upper: -1.88496")));
}

TEST(ArmConfigErrors, UnknownJointInAServo) {
  EXPECT_EQ("rx200.yaml: servos[5].joint: 'wrist_twist' is not listed under joints",
            config_error(replaced("joint: wrist_rotate, model", "joint: wrist_twist, model")));
}

TEST(ArmConfigErrors, SleepPoseOutsideLimits) {
  EXPECT_EQ("rx200.yaml: poses.sleep[2]: elbow 1.7 rad is outside -1.88496..1.62316 rad",
            config_error(replaced("sleep: [0.0, -1.80, 1.55, 0.8, 0.0]",
                                  "sleep: [0.0, -1.80, 1.70, 0.8, 0.0]")));
}

TEST(ArmConfigErrors, WrongNumberOfSleepAngles) {
  EXPECT_EQ("rx200.yaml: poses.sleep: expected 5 joint angles, got 4",
            config_error(
                replaced("sleep: [0.0, -1.80, 1.55, 0.8, 0.0]", "sleep: [0.0, -1.80, 1.55, 0.8]")));
  EXPECT_EQ("rx200.yaml: poses.sleep: expected 5 joint angles, got 6",
            config_error(replaced("sleep: [0.0, -1.80, 1.55, 0.8, 0.0]",
                                  "sleep: [0.0, -1.80, 1.55, 0.8, 0.0, 0.0]")));
}

TEST(ArmConfigErrors, NonNumericValues) {
  EXPECT_EQ("rx200.yaml: bus.velocity_limit: 'fast' is not an integer",
            config_error(replaced("velocity_limit: 131", "velocity_limit: fast")));
  EXPECT_EQ("rx200.yaml: joints[1].lower: 'abc' is not a number",
            config_error(replaced("{name: shoulder,     lower: -1.88496",
                                  "{name: shoulder,     lower: abc")));
  EXPECT_EQ("rx200.yaml: poses.sleep[1]: 'x' is not a number",
            config_error(replaced("sleep: [0.0, -1.80,", "sleep: [0.0, x,")));
  EXPECT_EQ("rx200.yaml: servos[0].id: 'one' is not an integer",
            config_error(replaced("{id: 1,", "{id: one,")));
}

TEST(ArmConfigErrors, InvalidYaml) {
  const std::string message =
      config_error(replaced("home:  [0.0, 0.0, 0.0, 0.0, 0.0]", "home:  [0.0, 0.0, 0.0, 0.0, 0.0"));
  EXPECT_THAT(message, HasSubstr("rx200.yaml: not valid YAML"));
  EXPECT_THAT(message, HasSubstr("line"));  // yaml-cpp says where
}

TEST(ArmConfigErrors, MissingFile) {
  const std::filesystem::path missing = ARMLAB_SOURCE_DIR "/config/no_such_arm.yaml";
  try {
    (void)load_arm_config(missing);
    FAIL() << "no ConfigError for " << missing;
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr(missing.string()));
    EXPECT_THAT(e.what(), HasSubstr("cannot open"));
  }
}

}  // namespace
}  // namespace armlab
