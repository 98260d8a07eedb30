// armlab-host refuses bad arguments before it does anything: numbers that are not finite
// (CLI11 reads "nan" and "inf" as numbers) and servos the arm description does not have,
// each with an error naming the argument and the value, and a nonzero exit code. No
// controller runs: the refusal comes before any connection.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "support/process.hpp"

namespace armlab::test {
namespace {

using namespace std::chrono_literals;

struct HostRun {
  int code = -1;
  std::string output;  // standard output and standard error
};

HostRun host(const std::vector<std::string>& rest) {
  // A port where nothing listens: a command that got as far as connecting would say so.
  std::vector<std::string> a{"--config", std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml",
                             "--controller", "127.0.0.1:1"};
  a.insert(a.end(), rest.begin(), rest.end());
  ChildProcess p(ARMLAB_HOST_EXE, a, true);
  const auto rc = p.wait_exit(10s);
  return {rc ? *rc : -1, p.output()};
}

TEST(HostArguments, EveryNumberThatIsNotFiniteIsRefusedNamingTheArgumentAndValue) {
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases{
      {{"fk", "nan", "0", "0", "0", "0"}, "fk: joint 1 (waist) is nan, not a finite number"},
      {{"fk", "0", "0", "inf", "0", "0"}, "fk: joint 3 (elbow) is inf, not a finite number"},
      {{"fk", "0", "0", "0", "0", "1e999"},
       "fk: joint 5 (wrist_rotate) is inf, not a finite number"},
      {{"ik", "0", "250", "nan", "90", "0"}, "ik: Z is nan, not a finite number"},
      {{"ik", "0", "250", "30", "90", "0", "--pitch-range", "nan"},
       "ik: --pitch-range is nan, not a finite number"},
      {{"move", "--joints", "0", "nan", "0", "0", "0"},
       "move: joint 2 (shoulder) is nan, not a finite number"},
      {{"move", "--pose", "0", "250", "30", "inf", "0"},
       "move: --pose PITCH is inf, not a finite number"},
      {{"pick", "100", "nan", "25"}, "pick: Y is nan, not a finite number"},
      {{"place", "100", "200", "0", "--yaw", "nan"}, "place: --yaw is nan, not a finite number"},
      {{"pick", "100", "200", "25", "--size", "nan"}, "pick: --size is nan, not a finite number"},
      {{"gripper", "close", "--effort", "nan"}, "gripper: --effort is nan, not a finite number"},
      {{"record", "/dev/null", "--seconds", "nan"},
       "record: --seconds is nan, not a finite number"},
      {{"birdseye", "out.png", "--calibration", "c.yaml", "--scale", "nan"},
       "birdseye: --scale is nan, not a finite number"},
      {{"calibrate-intrinsics", "--folder", "/nonexistent", "--square", "nan"},
       "calibrate-intrinsics: --square is nan, not a finite number"},
  };
  for (const Case& c : cases) {
    const HostRun r = host(c.args);
    std::string line = c.args.front();
    for (std::size_t i = 1; i < c.args.size(); ++i) line += " " + c.args[i];
    EXPECT_NE(r.code, 0) << line << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos)
        << line << ": expected '" << c.message << "' in:\n"
        << r.output;
  }
}

TEST(HostArguments, FiniteNumbersStillWork) {
  const HostRun r = host({"fk", "0", "-1.8", "1.55", "0.8", "0"});
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("tool (world)"), std::string::npos) << r.output;
}

TEST(HostArguments, RebootRefusesAnUnknownJointOrIdListingTheValidOnes) {
  for (const std::string& bad : {std::string("knee"), std::string("9"), std::string("-1")}) {
    const HostRun r = host({"reboot", "--", bad});
    EXPECT_EQ(r.code, 1) << bad << "\n" << r.output;
    EXPECT_NE(r.output.find("reboot: "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(bad), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("joints: waist, shoulder, elbow, wrist_angle, wrist_rotate, gripper"),
              std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("4 elbow"), std::string::npos) << r.output;
  }
}

}  // namespace
}  // namespace armlab::test
