// The check that a subcommand's numbers are finite (armlab/host/cli/finite_args.hpp).
#include "armlab/host/cli/finite_args.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "armlab/common/error.hpp"

namespace armlab::host {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::vector<std::string> names() {
  return {"waist", "shoulder", "elbow", "wrist_angle", "wrist_rotate", "gripper"};
}

std::string refusal(const FiniteArgs& f, const std::string& command) {
  try {
    f.check(command, names);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(FiniteArgs, FiniteValuesPassAndTheJointNamesAreNotReadForThem) {
  double effort = 0.5;
  std::vector<double> q{0, -1.8, 1.55, 0.8, 0};
  FiniteArgs f;
  f.value("--effort", effort).joints(q);
  EXPECT_NO_THROW(f.check(
      "move", []() -> std::vector<std::string> { throw Error("the arm description was read"); }));
}

TEST(FiniteArgs, TheFirstNonFiniteValueIsNamedWithItsLabel) {
  double effort = 0.5;
  std::vector<double> q{0, 0, 0, 0, 0};
  std::vector<double> pose{0, 250, 30, 90, 0};
  FiniteArgs f;
  f.joints(q).values({"X", "Y", "Z"}, pose).value("--effort", effort);
  EXPECT_EQ(refusal(f, "fk"), "");
  q[0] = kNan;
  EXPECT_EQ(refusal(f, "fk"), "fk: joint 1 (waist) is nan, not a finite number");
  q[0] = 0;
  q[2] = -kInf;
  EXPECT_EQ(refusal(f, "fk"), "fk: joint 3 (elbow) is -inf, not a finite number");
  q[2] = 0;
  pose[2] = kInf;
  EXPECT_EQ(refusal(f, "ik"), "ik: Z is inf, not a finite number");
  pose[2] = 0;
  pose[4] = kNan;  // past the labels
  EXPECT_EQ(refusal(f, "ik"), "ik: value 5 is nan, not a finite number");
  pose[4] = 0;
  effort = kNan;
  EXPECT_EQ(refusal(f, "gripper"), "gripper: --effort is nan, not a finite number");
}

TEST(FiniteArgs, RequireFiniteOnOneValue) {
  EXPECT_NO_THROW(require_finite("pick", "--yaw", 12.5));
  EXPECT_THROW(require_finite("pick", "--yaw", kNan), Error);
  EXPECT_THROW(require_finite("pick", "--yaw", -kInf), Error);
}

}  // namespace
}  // namespace armlab::host
