// The teach recording's format: what is written reads back the same, and a malformed
// recording is refused naming its line and the rule it breaks.
#include "armlab/host/motion/teach_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "armlab/common/error.hpp"
#include "support/process.hpp"

namespace armlab::host {
namespace {

const ArmConfig& config() {
  static const ArmConfig c = load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  return c;
}

std::vector<TeachStep> sample_steps() {
  const ArmConfig& c = config();
  return {
      {TeachStep::Kind::kWaypoint, {0.4, -0.2, 0.6, 0.8, 0.0}},
      {TeachStep::Kind::kClose, {}},
      // Values that print long, and each joint at a limit.
      {TeachStep::Kind::kWaypoint, {1.0 / 3.0, -2.0 / 7.0, 1e-17, std::nextafter(0.1, 1.0), -0.0}},
      {TeachStep::Kind::kWaypoint,
       {c.joints[0].lower, c.joints[1].upper, c.joints[2].lower, c.joints[3].upper,
        c.joints[4].lower}},
      {TeachStep::Kind::kOpen, {}},
  };
}

void expect_same(const std::vector<TeachStep>& got, const std::vector<TeachStep>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(to_string(got[i].kind), to_string(want[i].kind)) << "step " << i;
    ASSERT_EQ(got[i].waypoint.size(), want[i].waypoint.size()) << "step " << i;
    for (std::size_t j = 0; j < want[i].waypoint.size(); ++j)
      EXPECT_EQ(got[i].waypoint[j], want[i].waypoint[j])
          << "step " << i << " joint " << j << ": read " << got[i].waypoint[j] << ", wrote "
          << want[i].waypoint[j] << " (difference " << got[i].waypoint[j] - want[i].waypoint[j]
          << " rad)";
  }
}

TEST(TeachFile, WhatIsFormattedParsesBackBitForBit) {
  // Given waypoints and gripper events
  const std::vector<TeachStep> steps = sample_steps();
  // When they are formatted and parsed again
  const std::string text = format_teach(config(), steps);
  const std::vector<TeachStep> back = parse_teach(text, config(), "taught.yaml");
  // Then the same steps come back, every angle exactly
  expect_same(back, steps);
  EXPECT_NE(text.find("joints: [waist, shoulder, elbow, wrist_angle, wrist_rotate]"),
            std::string::npos)
      << text;
}

TEST(TeachFile, SavedFileLoadsBack) {
  test::TempDir dir;
  const std::string path = dir.path() + "/taught.yaml";
  save_teach(path, config(), sample_steps());
  expect_same(load_teach(path, config()), sample_steps());
}

TEST(TeachFile, AFileThatCannotBeReadIsNamed) {
  test::TempDir dir;
  const std::string path = dir.path() + "/missing.yaml";
  try {
    (void)load_teach(path, config());
    FAIL() << "loaded " << path;
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": cannot read the recording");
  }
}

std::string refusal(const std::string& text) {
  try {
    const auto steps = parse_teach(text, config(), "taught.yaml");
    return "accepted " + std::to_string(steps.size()) + " steps";
  } catch (const ConfigError& e) {
    return e.what();
  }
}

TEST(TeachFile, AMalformedRecordingIsRefusedNamingTheLineAndTheRule) {
  const std::string joints = "joints: [waist, shoulder, elbow, wrist_angle, wrist_rotate]\n";
  struct Case {
    std::string text, message;
  };
  const std::vector<Case> cases{
      {joints + "steps:\n  - {waypoint: [0, 0, 0, 0, 0]}\n  - {waypoint: [0, 0, 1.9, 0, 0]}\n",
       "taught.yaml:4: steps[1]: elbow 1.9 rad is outside -1.88496..1.62316 rad"},
      {joints + "steps:\n  - {waypoint: [0, 0, 0, 0]}\n",
       "taught.yaml:3: steps[0]: 4 angles, expected 5"},
      {joints + "steps:\n  - waypoint:\n      - 0\n      - 0\n      - .nan\n      - 0\n      - 0\n",
       "taught.yaml:6: steps[0]: elbow nan rad is outside -1.88496..1.62316 rad"},
      {joints + "steps:\n  - {waypoint: [0, zero, 0, 0, 0]}\n",
       "taught.yaml:3: steps[0]: shoulder 'zero' is not a number"},
      {joints + "steps:\n  - {waypoint: 0.5}\n",
       "taught.yaml:3: steps[0]: waypoint: expected a list of 5 angles"},
      {joints + "steps:\n  - {gripper: close}\n  - {gripper: sideways}\n",
       "taught.yaml:4: steps[1]: gripper 'sideways' must be open or close"},
      {joints + "steps:\n  - {gripper: close}\n  - {pause: 2}\n",
       "taught.yaml:4: steps[1]: expected 'waypoint' or 'gripper'"},
      {joints + "steps: []\n", "taught.yaml:2: steps: expected a non-empty list"},
      {joints, "taught.yaml:1: steps: expected a non-empty list"},
      {"steps:\n  - {gripper: close}\n", "taught.yaml:1: joints must list the 5 arm joints"},
      {"joints: [waist, shoulder, elbow]\nsteps:\n  - {gripper: close}\n",
       "taught.yaml:1: joints must list the 5 arm joints"},
      {"joints: [waist, shoulder, knee, wrist_angle, wrist_rotate]\nsteps:\n  - {gripper: open}\n",
       "taught.yaml:1: joints[2] is 'knee', expected 'elbow'"},
      {"# a comment\n\njust words\n", "taught.yaml:3: expected a map of 'joints' and 'steps'"},
      {"", "taught.yaml:1: expected a map of 'joints' and 'steps'"},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(refusal(c.text), c.message) << "recording:\n" << c.text;
  }
  // A YAML syntax error names its line too.
  const std::string broken = refusal(joints + "steps:\n  - {waypoint: [0, 0, 0, 0, 0}\n");
  EXPECT_EQ(broken.rfind("taught.yaml:3: ", 0), 0u) << broken;
}

}  // namespace
}  // namespace armlab::host
