// Unit tests of what a refused trajectory's Ack says (controller/src/trajectory.cpp and the
// codec's door checks): every field at fault is named, with the joint only when the joint is
// at fault, from a JointTrajectory message as a client sends it. And the size of the largest
// legal ClientMessage against the server's cap, and the refusal of a message over it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/controller/command_codec.hpp"
#include "armlab/controller/command_server.hpp"
#include "controller.pb.h"

namespace armlab::controller {
namespace {

namespace pb = armlab::controller::v1;
using testing::HasSubstr;
using testing::Not;

const ArmConfig& config() {
  static const ArmConfig c = load_arm_config(ARMLAB_SOURCE_DIR "/config/rx200.yaml");
  return c;
}

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// The elbow alone (not the waist) at rest over two waypoints, with velocities and
// accelerations when `derivatives`.
pb::JointTrajectory elbow_only(bool derivatives) {
  pb::JointTrajectory m;
  m.add_joint_names("elbow");
  for (int k = 0; k < 2; ++k) {
    pb::Waypoint* w = m.add_points();
    w->set_time_from_start(1.0 + k);
    w->add_positions(0.1 * k);
    if (derivatives) {
      w->add_velocities(0);
      w->add_accelerations(0);
    }
  }
  return m;
}

std::string refusal(const pb::JointTrajectory& m) {
  auto t = std::make_unique<Trajectory>();
  const JointVector held{};
  return decode_trajectory(config(), JointLimits::from(config()), 0.005, m, held, *t);
}

TEST(TrajectoryRefusalText, ANonFiniteTimeNamesTimeFromStartNotAJoint) {
  for (const double bad : {kNan, kInf, -kInf}) {
    // Given an elbow-only trajectory whose first time_from_start is not finite
    pb::JointTrajectory m = elbow_only(false);
    m.mutable_points(0)->set_time_from_start(bad);
    // Then the refusal names the time field and its value, and no joint
    const std::string text = refusal(m);
    const std::string value = std::isnan(bad) ? "nan" : (bad > 0 ? "inf" : "-inf");
    EXPECT_EQ(text, "waypoint 0: time_from_start is " + value + ", not a finite number");
    EXPECT_THAT(text, Not(HasSubstr("waist")));
    EXPECT_THAT(text, Not(HasSubstr("elbow")));
  }
}

TEST(TrajectoryRefusalText, ANonFiniteJointValueNamesTheJointAndTheField) {
  struct Case {
    int field;  // 0 position, 1 velocity, 2 acceleration
    double value;
    std::string expected;
  };
  const std::vector<Case> cases{
      {0, kNan, "waypoint 1: elbow position is nan, not a finite number"},
      {1, kInf, "waypoint 1: elbow velocity is inf, not a finite number"},
      {2, -kInf, "waypoint 1: elbow acceleration is -inf, not a finite number"},
  };
  for (const Case& c : cases) {
    // Given the elbow's value of that field at waypoint 1 not finite
    pb::JointTrajectory m = elbow_only(true);
    pb::Waypoint* w = m.mutable_points(1);
    if (c.field == 0) w->set_positions(0, c.value);
    if (c.field == 1) w->set_velocities(0, c.value);
    if (c.field == 2) w->set_accelerations(0, c.value);
    // Then the refusal names the elbow, the field and the value
    EXPECT_EQ(refusal(m), c.expected) << "field " << c.field;
  }
}

TEST(TrajectoryRefusalText, AMovingLastWaypointNamesTheField) {
  pb::JointTrajectory m = elbow_only(true);
  m.mutable_points(1)->set_velocities(0, 0.25);
  EXPECT_EQ(refusal(m),
            "waypoint 1: the last waypoint must be at rest, but elbow has velocity 0.25 rad/s");
  m = elbow_only(true);
  m.mutable_points(1)->set_accelerations(0, 0.5);
  EXPECT_EQ(refusal(m),
            "waypoint 1: the last waypoint must be at rest, but elbow has "
            "acceleration 0.5 rad/s^2");
}

TEST(TrajectoryRefusalText, EachToleranceIsNamed) {
  pb::JointTrajectory m = elbow_only(false);
  m.set_path_tolerance(kNan);
  EXPECT_EQ(refusal(m), "path_tolerance nan: tolerances must be finite and >= 0");
  m = elbow_only(false);
  m.set_goal_time_tolerance(-1);
  EXPECT_EQ(refusal(m), "goal_time_tolerance -1: tolerances must be finite and >= 0");
}

// --- the size of legal messages ----------------------------------------------------------

// A ClientMessage with a trajectory of kMaxWaypoints waypoints over every arm joint, with
// velocities and accelerations, and every field at a value that takes its longest encoding.
pb::ClientMessage largest_trajectory() {
  pb::ClientMessage m;
  m.set_sequence(std::numeric_limits<std::uint64_t>::max());
  pb::JointTrajectory* t = m.mutable_trajectory();
  t->set_id(std::numeric_limits<std::uint64_t>::max());
  for (std::size_t j = 0; j < config().arm_joint_count(); ++j)
    t->add_joint_names(config().joints[j].name);
  for (std::size_t k = 0; k < kMaxWaypoints; ++k) {
    pb::Waypoint* w = t->add_points();
    w->set_time_from_start(0.01 * static_cast<double>(k + 1));
    for (std::size_t j = 0; j < config().arm_joint_count(); ++j) {
      w->add_positions(0.1);
      w->add_velocities(0.1);
      w->add_accelerations(0.1);
    }
  }
  t->set_path_tolerance(0.1);
  t->set_goal_tolerance(0.1);
  t->set_goal_time_tolerance(0.1);
  return m;
}

TEST(TrajectoryRefusalText, TheLargestLegalMessageFitsTheCapTwice) {
  const pb::ClientMessage m = largest_trajectory();
  const std::size_t size = m.ByteSizeLong();
  const std::size_t cap = ServerLimits{}.max_message;
  std::printf("largest legal ClientMessage: %zu bytes (%zu joints); bound %zu; cap %zu\n", size,
              config().arm_joint_count(), largest_client_message(), cap);
  EXPECT_LE(size, largest_client_message());
  EXPECT_LE(2 * largest_client_message(), cap);
  EXPECT_EQ(cap, 262144U);
}

TEST(TrajectoryRefusalText, AMessageOverTheCapIsRefusedNamingTheLimit) {
  EXPECT_EQ(oversized_error(53000123, 262144),
            "message of 53000123 bytes exceeds the limit of 262144 bytes (a trajectory has at "
            "most 512 waypoints)");
  // The sequence comes from the message's first bytes when they hold it
  const std::string bytes = largest_trajectory().SerializeAsString();
  EXPECT_EQ(leading_sequence(std::string_view(bytes).substr(0, 32)),
            std::numeric_limits<std::uint64_t>::max());
  pb::ClientMessage small;
  small.set_sequence(300);
  small.mutable_heartbeat();
  EXPECT_EQ(leading_sequence(small.SerializeAsString()), 300U);
  // And is 0 when they do not (no sequence, or cut short)
  pb::ClientMessage none;
  none.mutable_heartbeat();
  EXPECT_EQ(leading_sequence(none.SerializeAsString()), 0U);
  EXPECT_EQ(leading_sequence(std::string_view(bytes).substr(0, 4)), 0U);
  EXPECT_EQ(leading_sequence(""), 0U);
}

}  // namespace
}  // namespace armlab::controller
