// The fault matrix (docs/faults.md): every fault armlab-hil can inject, in every state of
// armlab-controller (torque off, holding, executing a trajectory, after an emergency stop),
// and what the controller does about it: its lifecycle, the trajectory's end and reason,
// the counters that see it, what the state stream says, and whether the arm stays at rest.
// One case per pair; each starts its own emulator and controller.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <thread>

#include "armlab/dxl/protocol.hpp"
#include "support/controller_fixture.hpp"

namespace armlab::test {
namespace {

using namespace std::chrono_literals;
namespace pb = armlab::controller::v1;

enum class ArmState { kTorqueOff, kHolding, kExecuting, kAfterEmergencyStop };
enum class Fault {
  kSomeRepliesDropped,
  kEveryReplyDropped,
  kStatusBytesCorrupted,
  kInstructionBytesCorrupted,
  kRepliesSlightlyLate,
  kRepliesTooLate,
  kSilentServo,
  kInputVoltage,
  kOverheating,
  kMotorEncoder,
  kElectricalShock,
  kOverload,
};

constexpr std::uint8_t kElbowServo = 4;  // the servo the single-servo faults hit

const char* name_of(ArmState s) {
  switch (s) {
    case ArmState::kTorqueOff:
      return "TorqueOff";
    case ArmState::kHolding:
      return "Holding";
    case ArmState::kExecuting:
      return "Executing";
    case ArmState::kAfterEmergencyStop:
      return "AfterEmergencyStop";
  }
  return "?";
}

const char* name_of(Fault f) {
  switch (f) {
    case Fault::kSomeRepliesDropped:
      return "TwoPercentOfRepliesDropped";
    case Fault::kEveryReplyDropped:
      return "EveryReplyDropped";
    case Fault::kStatusBytesCorrupted:
      return "OnePercentOfStatusBytesCorrupted";
    case Fault::kInstructionBytesCorrupted:
      return "OnePercentOfInstructionBytesCorrupted";
    case Fault::kRepliesSlightlyLate:
      return "Replies200usLate";
    case Fault::kRepliesTooLate:
      return "Replies20msLate";
    case Fault::kSilentServo:
      return "ElbowSilent";
    case Fault::kInputVoltage:
      return "InputVoltageError";
    case Fault::kOverheating:
      return "OverheatingError";
    case Fault::kMotorEncoder:
      return "MotorEncoderError";
    case Fault::kElectricalShock:
      return "ElectricalShockError";
    case Fault::kOverload:
      return "OverloadError";
  }
  return "?";
}

std::uint8_t hardware_bit(Fault f) {
  switch (f) {
    case Fault::kInputVoltage:
      return dxl::hw_error::kInputVoltage;
    case Fault::kOverheating:
      return dxl::hw_error::kOverheating;
    case Fault::kMotorEncoder:
      return dxl::hw_error::kMotorEncoder;
    case Fault::kElectricalShock:
      return dxl::hw_error::kElectricalShock;
    case Fault::kOverload:
      return dxl::hw_error::kOverload;
    default:
      return 0;
  }
}

// What docs/faults.md says happens.
struct Expected {
  bool fault = false;               // the controller enters FAULT
  std::string fault_reason;         // ... and its reason says this
  bool trajectory_ends = true;      // executing: SUCCEEDED (false: ABORTED)
  std::string abort_reason;         // ... an abort's reason says this
  bool read_timeouts = false;       // the read-timeout count rises
  bool bad_packets = false;         // the CRC-error or read-timeout count rises
  std::uint8_t hardware_error = 0;  // servo 4's streamed Hardware Error Status
  bool torque_lost = false;         // servo 4's torque goes off (its Shutdown bits)
  bool servo_silent = false;        // servo 4 streamed as not responding
  bool servo_named = false;         // ... and missing reads in a row up to the fault's count
};

Expected expected(Fault f, ArmState s) {
  Expected e;
  const bool executing = s == ArmState::kExecuting;
  switch (f) {
    case Fault::kSomeRepliesDropped:
      e.read_timeouts = true;
      break;
    case Fault::kStatusBytesCorrupted:
    case Fault::kInstructionBytesCorrupted:
      e.bad_packets = true;
      break;
    case Fault::kRepliesSlightlyLate:
      break;
    case Fault::kEveryReplyDropped:
    case Fault::kRepliesTooLate:
    case Fault::kSilentServo:
      e.fault = true;
      e.fault_reason = f == Fault::kSilentServo ? "servo 4 (elbow): no answer for 25 cycles"
                                                : "no answer for 25 cycles";
      e.trajectory_ends = false;
      e.abort_reason = "the bus stopped answering: fault";
      e.read_timeouts = true;
      e.servo_silent = true;
      e.servo_named = f == Fault::kSilentServo;
      break;
    case Fault::kInputVoltage:
    case Fault::kOverheating:
    case Fault::kMotorEncoder:
    case Fault::kElectricalShock:
    case Fault::kOverload:
      e.hardware_error = hardware_bit(f);
      e.torque_lost = (e.hardware_error & 0x34) != 0;  // Shutdown's factory value, 52
      e.trajectory_ends = false;
      e.abort_reason =
          "servo 4 (elbow) hardware error: " + dxl::describe_hardware_error(e.hardware_error);
      break;
  }
  if (!executing) e.trajectory_ends = true;
  return e;
}

using Case = std::tuple<Fault, ArmState>;

class FaultMatrix : public ControllerTest, public ::testing::WithParamInterface<Case> {
 protected:
  void SetUp() override {
    start();
    client_ = connect();
    // Configured: the controller has left UNCONFIGURED.
    const auto until = std::chrono::steady_clock::now() + 10s;
    while (client_->status().lifecycle() == pb::ControllerStatus::UNCONFIGURED &&
           std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(20ms);
  }

  // Brings the controller into `s`; executing: returns the running trajectory's id.
  std::uint64_t enter(ArmState s) {
    if (s == ArmState::kTorqueOff) {
      client_->set_torque(false);
      return 0;
    }
    client_->set_torque(true);
    std::this_thread::sleep_for(100ms);
    if (s == ArmState::kHolding) return 0;
    host::JointTrajectory t;
    t.joint_names = {"waist", "elbow"};
    t.points.push_back({2.0, {0.8, 0.4}, {}, {}});
    const std::uint64_t id = client_->send_trajectory(t);
    std::this_thread::sleep_for(400ms);
    if (s == ArmState::kExecuting) return id;
    client_->emergency_stop();
    const auto r = client_->wait_result(id, 2s);
    EXPECT_TRUE(r && r->state == "ABORTED") << "the emergency stop ends the trajectory";
    std::this_thread::sleep_for(200ms);
    return 0;
  }

  void inject(Fault f) {
    switch (f) {
      case Fault::kSomeRepliesDropped:
        hil_control_->set_faults({.seed = 3, .drop_status_fraction = 0.02});
        break;
      case Fault::kEveryReplyDropped:
        hil_control_->set_faults({.seed = 3, .drop_status_fraction = 1.0});
        break;
      case Fault::kStatusBytesCorrupted:
        hil_control_->set_faults({.seed = 3, .corrupt_byte_fraction = 0.01});
        break;
      case Fault::kInstructionBytesCorrupted:
        hil_control_->set_faults({.seed = 3, .corrupt_instruction_fraction = 0.01});
        break;
      case Fault::kRepliesSlightlyLate:
        hil_control_->set_faults({.seed = 3, .extra_delay_us = 200});
        break;
      case Fault::kRepliesTooLate:
        hil_control_->set_faults({.seed = 3, .extra_delay_us = 20000});
        break;
      case Fault::kSilentServo:
        hil_control_->set_silent(kElbowServo, true);
        break;
      default:
        hil_control_->inject_hardware_error(kElbowServo, hardware_bit(f));
        break;
    }
  }

  bool torque_enabled(std::uint8_t id) {
    const armlab::hil::v1::BusState bus = hil_control_->state();
    for (const auto& sv : bus.servos())
      if (sv.id() == id) return sv.torque_enabled();
    return false;
  }

  std::unique_ptr<host::ControllerClient> client_;
};

TEST_P(FaultMatrix, TheControllerDoesWhatTheTableSays) {
  const auto [fault, state] = GetParam();
  const Expected want = expected(fault, state);
  const std::uint64_t id = enter(state);
  const pb::ControllerStatus before = client_->status();
  const pb::ControllerStatus::Lifecycle start_lifecycle = before.lifecycle();
  ASSERT_EQ(start_lifecycle, state == ArmState::kTorqueOff ? pb::ControllerStatus::TORQUE_OFF
                                                           : pb::ControllerStatus::ACTIVE)
      << before.fault_reason();
  inject(fault);

  // Executing: the trajectory's end; otherwise a second of the fault.
  if (id != 0) {
    const auto r = client_->wait_result(id, 4s);
    ASSERT_TRUE(r) << "no result for the trajectory";
    if (want.trajectory_ends) {
      EXPECT_EQ(r->state, "SUCCEEDED") << r->reason;
    } else {
      EXPECT_EQ(r->state, "ABORTED") << r->reason;
      EXPECT_NE(r->reason.find(want.abort_reason), std::string::npos)
          << "reason '" << r->reason << "', expected it to say '" << want.abort_reason << "'";
    }
  } else {
    std::this_thread::sleep_for(1s);
  }
  std::this_thread::sleep_for(300ms);  // past the 25 cycles of a fault and a stop's braking
  const pb::ControllerStatus after = client_->status();
  if (want.fault) {
    EXPECT_EQ(after.lifecycle(), pb::ControllerStatus::FAULT);
    EXPECT_NE(after.fault_reason().find(want.fault_reason), std::string::npos)
        << "fault reason '" << after.fault_reason() << "', expected '" << want.fault_reason << "'";
  } else {
    EXPECT_EQ(after.lifecycle(), start_lifecycle) << after.fault_reason();
  }
  const auto& b = before.loop();
  const auto& a = after.loop();
  if (want.read_timeouts) {
    EXPECT_GT(a.read_timeouts(), b.read_timeouts());
  }
  if (want.bad_packets) {
    EXPECT_GT(a.crc_errors() + a.read_timeouts(), b.crc_errors() + b.read_timeouts())
        << "crc errors " << a.crc_errors() << ", timeouts " << a.read_timeouts();
  }

  // What the state stream says of servo 4; a silent bus is never streamed as fresh.
  const pb::JointState js = client_->next_state(1s);
  bool seen = false;
  for (const pb::ServoHealth& h : js.servos()) {
    if (h.id() != kElbowServo) continue;
    seen = true;
    if (want.hardware_error != 0) {
      EXPECT_EQ(h.hardware_error(), want.hardware_error) << h.hardware_error_text();
      EXPECT_EQ(h.hardware_error_text(), dxl::describe_hardware_error(want.hardware_error));
    }
    if (want.servo_silent) {
      EXPECT_FALSE(h.responding());
      if (want.servo_named) {
        EXPECT_GE(h.consecutive_misses(), 25U) << after.fault_reason();
      }
    }
  }
  EXPECT_TRUE(seen) << "servo 4 missing from the state stream";
  if (want.servo_silent) {
    EXPECT_GT(js.age(), 0.1) << "a silent servo's data streamed as fresh";
  }
  if (want.hardware_error != 0) {
    EXPECT_EQ(torque_enabled(kElbowServo), !want.torque_lost && state != ArmState::kTorqueOff)
        << "servo 4's torque after " << dxl::describe_hardware_error(want.hardware_error);
  }

  // The arm is at rest: the waist (not the faulted servo's joint) does not move.
  const double waist = truth()[0];
  std::this_thread::sleep_for(300ms);
  EXPECT_NEAR(truth()[0], waist, 2e-3) << "the waist still moves";
}

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  return std::string(name_of(std::get<0>(info.param))) + "_" + name_of(std::get<1>(info.param));
}

INSTANTIATE_TEST_SUITE_P(
    EveryFaultInEveryState, FaultMatrix,
    ::testing::Combine(::testing::Values(Fault::kSomeRepliesDropped, Fault::kEveryReplyDropped,
                                         Fault::kStatusBytesCorrupted,
                                         Fault::kInstructionBytesCorrupted,
                                         Fault::kRepliesSlightlyLate, Fault::kRepliesTooLate,
                                         Fault::kSilentServo, Fault::kInputVoltage,
                                         Fault::kOverheating, Fault::kMotorEncoder,
                                         Fault::kElectricalShock, Fault::kOverload),
                       ::testing::Values(ArmState::kTorqueOff, ArmState::kHolding,
                                         ArmState::kExecuting, ArmState::kAfterEmergencyStop)),
    case_name);

}  // namespace
}  // namespace armlab::test
