#include "armlab/controller/bus_procedure.hpp"

#include "armlab/dxl/control_table.hpp"

namespace armlab::controller {

using Code = CommandResult::Code;
using Why = CommandResult::Why;

void BusProcedures::begin(Step step, const CommandResult& r) noexcept {
  step_ = step;
  result_ = r;
  servo_ = 0;
  torque_after_ = false;
  restore_index_ = 0;
  tries_ = 0;
  until_ = {};
}

void BusProcedures::torque(bool on, const CommandResult& r) noexcept {
  target_ = on;
  begin(Step::kTorque, r);
}

void BusProcedures::reboot(std::size_t servo, std::uint8_t id, bool torque_after,
                           const CommandResult& r) noexcept {
  begin(Step::kReboot, r);
  result_.servo_id = id;
  servo_ = servo;
  torque_after_ = torque_after;
}

void BusProcedures::interrupt(Lifecycle lifecycle) noexcept {
  if (busy()) finish(Code::kNotAllowed, Why::kInterrupted, lifecycle);
}

void BusProcedures::finish(Code code, Why why, Lifecycle lifecycle) noexcept {
  CommandResult r = result_;
  r.code = code;
  r.why = why;
  r.lifecycle = lifecycle;
  results_.push(r);
  begin(Step::kNone, CommandResult{});
  rebooting_ = 0;
}

void BusProcedures::reboot_back() noexcept {
  step_ = Step::kRestoreProfile;
  restore_index_ = 0;
  tries_ = 0;
}

std::uint16_t BusProcedures::restore_address() const noexcept {
  return restore_index_ == 0 ? dxl::reg::kProfileAcceleration : dxl::reg::kProfileVelocity;
}

BusProcedures::Exchange BusProcedures::next(bool goals_written) const noexcept {
  Exchange x;
  x.servo = servo_;
  switch (step_) {
    case Step::kTorque:
      if (target_ && !goals_written) break;  // the goals first: next cycle
      x.kind = Exchange::Kind::kTorque;
      x.enable = target_;
      break;
    case Step::kReboot:
      x.kind = Exchange::Kind::kReboot;
      break;
    case Step::kRebootWait:
      x.kind = Exchange::Kind::kHealthRead;
      break;
    case Step::kRestoreProfile:
      // RAM settings are back at their defaults after a reboot; the EEPROM ones persist.
      x.kind = Exchange::Kind::kWriteRegister;
      x.address = restore_address();
      x.value = 0;
      x.size = 4;
      break;
    case Step::kRestoreTorque:
      if (!goals_written) break;  // the goal first (a skipped or failed write: next cycle)
      x.kind = Exchange::Kind::kWriteRegister;
      x.address = dxl::reg::kTorqueEnable;
      x.value = 1;
      x.size = 1;
      break;
    case Step::kNone:
      break;
  }
  return x;
}

BusProcedures::Outcome BusProcedures::done(bool answered, Clock::time_point now,
                                           Lifecycle& lifecycle) noexcept {
  switch (step_) {
    case Step::kTorque:
      if (!answered) {
        finish(Code::kBusError, Why::kNoAnswer, lifecycle);
        break;
      }
      torque_on_ = target_;
      if (lifecycle != Lifecycle::kFault)
        lifecycle = target_ ? Lifecycle::kActive : Lifecycle::kTorqueOff;
      finish(Code::kOk, Why::kNone, lifecycle);
      break;
    case Step::kReboot:
      if (answered) {
        step_ = Step::kRebootWait;
        until_ = now + kRebootTime;
        rebooting_ = result_.servo_id;
      } else if (++tries_ >= kTries) {
        finish(Code::kBusError, Why::kRebootNoAnswer, lifecycle);
      }
      break;
    case Step::kRestoreProfile:
      if (answered) {
        tries_ = 0;
        if (++restore_index_ < 2) break;
        if (!torque_after_) {
          finish(Code::kOk, Why::kNone, lifecycle);
          break;
        }
        // Torque back on where the arm is now, its goal written first.
        step_ = Step::kRestoreTorque;
        return Outcome::kHoldAndRewriteGoals;
      }
      if (++tries_ >= kTries) {
        result_.address = restore_address();
        finish(Code::kBusError, Why::kRestoreFailed, lifecycle);
      }
      break;
    case Step::kRestoreTorque:
      if (answered) {
        finish(Code::kOk, Why::kNone, lifecycle);
      } else if (++tries_ >= kTries) {
        result_.address = dxl::reg::kTorqueEnable;
        finish(Code::kBusError, Why::kRestoreFailed, lifecycle);
      }
      break;
    case Step::kRebootWait:
      if (answered) {
        reboot_back();
      } else if (now > until_) {
        finish(Code::kBusError, Why::kRebootNotBack, lifecycle);
      }
      break;
    case Step::kNone:
      break;
  }
  return Outcome::kNothing;
}

}  // namespace armlab::controller
