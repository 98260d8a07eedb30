// Bus procedures: the commands that need the bus, run over cycles, one exchange a cycle in
// the room the period leaves (BusBudget). Torque on and off is one Sync Write of Torque
// Enable, after goals were written for torque on (so the arm holds where it is). A reboot is
// the Reboot instruction, a wait until the servo answers again (the state read, or for a
// servo outside it a health read; at most kRebootTime), Profile Acceleration and Velocity
// written back to 0 (RAM comes back at its defaults), and, when torque was on, its goal
// written and Torque Enable 1. A failing step is tried kTries times. An emergency stop
// interrupts the procedure in progress, which then ends kInterrupted.
//
// Owns: the procedure in progress, the torque the servos were last told, the results ring.
// Inputs: the command that starts one; each cycle, whether goals were written and whether
// the rebooting servo answered the state read; the outcome of the exchange it asked for.
// Outputs: the next exchange to make (next()), the lifecycle after a torque change, what
// the core must do (hold and rewrite goals before torque comes back), results. Never
// touches the bus itself, never allocates.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>

#include "armlab/controller/bus_master.hpp"
#include "armlab/controller/control_types.hpp"

namespace armlab::controller {

class BusProcedures {
 public:
  using Clock = std::chrono::steady_clock;
  using ServoMask = std::array<bool, kMaxServos>;
  static constexpr std::size_t kNone = kMaxServos;
  static constexpr auto kRebootTime = std::chrono::seconds(3);  // for a servo to answer again
  static constexpr int kTries = 5;                              // cycles a failing step is tried

  enum class Step : std::uint8_t {
    kNone,
    kTorque,          // Sync Write of Torque Enable
    kReboot,          // the Reboot instruction
    kRebootWait,      // until the servo answers the state read (or a health read) again
    kRestoreProfile,  // Profile Acceleration, then Profile Velocity back to 0
    kRestoreTorque,   // Torque Enable 1 on the rebooted servo, its goal written first
  };
  // One exchange on the bus, for the core to make.
  struct Exchange {
    enum class Kind : std::uint8_t { kNone, kTorque, kReboot, kHealthRead, kWriteRegister } kind{};
    std::size_t servo = 0;      // index in the arm description
    bool enable = false;        // kTorque
    std::uint16_t address = 0;  // kWriteRegister
    std::int64_t value = 0;
    std::size_t size = 0;  // [bytes]
  };
  // What the core must do after an exchange.
  enum class Outcome : std::uint8_t { kNothing, kHoldAndRewriteGoals };

  explicit BusProcedures(const ServoMask& in_state_read) noexcept : in_read_(in_state_read) {}

  // Starts a procedure (a previous one is dropped without a result). `r` is the result to
  // complete when it ends.
  void torque(bool on, const CommandResult& r) noexcept;
  void reboot(std::size_t servo, std::uint8_t id, bool torque_after,
              const CommandResult& r) noexcept;
  // Ends the procedure in progress, if any, as interrupted.
  void interrupt(Lifecycle lifecycle) noexcept;

  // The cycle: after the state read (the rebooting servo answered it, or not yet).
  void after_read(bool servo_fresh, Clock::time_point now, Lifecycle lifecycle) noexcept {
    if (step_ != Step::kRebootWait || !in_read_[servo_]) return;
    if (servo_fresh) {
      reboot_back();
    } else if (now > until_) {
      finish(CommandResult::Code::kBusError, CommandResult::Why::kRebootNotBack, lifecycle);
    }
  }
  // The exchange wanted this cycle (kNone: waiting for goals to be written first).
  [[nodiscard]] Exchange next(bool goals_written) const noexcept;
  // The exchange next() asked for was made; `answered`: it succeeded. May change `lifecycle`.
  [[nodiscard]] Outcome done(bool answered, Clock::time_point now, Lifecycle& lifecycle) noexcept;

  [[nodiscard]] bool busy() const noexcept { return step_ != Step::kNone; }
  [[nodiscard]] Step step() const noexcept { return step_; }
  // Whether next() would ask for an exchange (a reboot's wait needs one only for a servo
  // outside the state read).
  [[nodiscard]] bool wants_exchange() const noexcept {
    if (step_ == Step::kRebootWait) return !in_read_[servo_];
    return step_ != Step::kNone;
  }
  [[nodiscard]] bool torque_write_next() const noexcept { return step_ == Step::kTorque; }
  [[nodiscard]] bool torque_coming() const noexcept { return step_ == Step::kTorque && target_; }
  // Goals that torque goes on over must be written: they never give way.
  [[nodiscard]] bool goals_must_go() const noexcept {
    return torque_coming() || step_ == Step::kRestoreTorque;
  }
  // The servo expected to be silent (kNone: none), and the rebooting one's ID (0: none).
  [[nodiscard]] std::size_t silent_servo() const noexcept {
    return step_ == Step::kRebootWait ? servo_ : kNone;
  }
  [[nodiscard]] std::size_t servo() const noexcept { return servo_; }
  [[nodiscard]] std::uint8_t rebooting() const noexcept { return rebooting_; }
  [[nodiscard]] bool torque_on() const noexcept { return torque_on_; }  // last told the servos
  [[nodiscard]] bool pop_result(CommandResult& out) noexcept { return results_.pop(out); }

 private:
  void begin(Step step, const CommandResult& r) noexcept;
  void finish(CommandResult::Code code, CommandResult::Why why, Lifecycle lifecycle) noexcept;
  void reboot_back() noexcept;  // the servo answers again: restore its settings
  [[nodiscard]] std::uint16_t restore_address() const noexcept;

  ServoMask in_read_;
  Step step_ = Step::kNone;
  CommandResult result_{};
  std::size_t servo_ = 0;  // the servo a reboot is for
  bool torque_after_ = false;
  int restore_index_ = 0;
  int tries_ = 0;
  Clock::time_point until_{};  // kRebootWait: give up then
  std::uint8_t rebooting_ = 0;
  bool target_ = false;     // the torque being set
  bool torque_on_ = false;  // what the servos were last told
  // Results (an interrupted one and the emergency stop's may both be due).
  Ring<CommandResult, 4> results_;
};

}  // namespace armlab::controller
