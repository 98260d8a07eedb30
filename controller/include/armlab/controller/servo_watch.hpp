// The servo watch: each servo's health as the cycle sees it. A servo that misses a state
// read keeps its last values, and they age; the bus is in fault when one servo has missed
// read_failures_to_fault reads in a row and been silent for read_silence_to_fault (at a
// high rate the cycles alone would make a short stall of the machine a fault). Servos
// outside the state read (a shadow) are watched by their health reads, which are also
// retried each cycle until they answer. A status whose alert bit is set says a hardware
// error is latched; the watch asks for its bits to be read (alerted_servo()), and records
// them. Voltage and temperature are read one servo at a time, ten times a second.
//
// Owns: per-servo misses, last answer, alert and hardware error bits, voltage and
// temperature, and the health read's schedule. Inputs: the state read's replies, health
// and Hardware Error Status replies, the cycle count. Outputs: findings (a new alert, a
// fault and its servo), what to read next, the published health (publish()). Never touches
// the bus itself, never allocates; the lifecycle is the caller's (it enters the fault).
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <span>

#include "armlab/common/arm_config.hpp"
#include "armlab/controller/bus_master.hpp"
#include "armlab/controller/control_types.hpp"
#include "armlab/dxl/protocol.hpp"

namespace armlab::controller {

class ServoWatch {
 public:
  using Clock = std::chrono::steady_clock;
  using ServoMask = std::array<bool, kMaxServos>;
  static constexpr std::size_t kNone = kMaxServos;  // no servo

  // What a reply told: a new alert (the motion must stop) or a fault (the bus lost `servo`).
  struct Finding {
    bool alert = false;
    bool fault = false;
    StateSnapshot::FaultReason reason = StateSnapshot::FaultReason::kNone;
    std::size_t servo = kNone;
  };

  // `in_state_read[i]`: servo i (arm description order) answers the state read every cycle.
  ServoWatch(const ArmConfig& config, const ServoMask& in_state_read) noexcept;

  // After a state read: misses, staleness and whether they make a fault. `exempt` (a servo
  // rebooting, or kNone) is expected to be silent and counts for neither.
  [[nodiscard]] Finding after_read(std::span<const ServoReading> readings, Clock::time_point now,
                                   std::size_t exempt) noexcept;
  // A status's error byte from servo i: true when it raises a new alert.
  [[nodiscard]] bool note_status(std::size_t i, std::uint8_t error) noexcept {
    if ((error & dxl::kAlertBit) == 0) {
      known_[i] = 0;
      alert_[i] = false;
      return false;
    }
    if (known_[i] != 0 || alert_[i]) return false;
    alert_[i] = true;
    return true;
  }
  // One more cycle: a health read falls due every health_every cycles, none in fault.
  void tick(bool in_fault) noexcept {
    if (++cycles_ % health_every_ == 0 && !in_fault) health_due_ = true;
  }

  // The health read: which servo (the schedule moves on), then its reply.
  [[nodiscard]] std::size_t begin_health_read() noexcept;
  [[nodiscard]] Finding health_read(std::size_t i, bool answered, std::uint16_t voltage,
                                    std::uint8_t temperature, std::uint8_t error,
                                    Clock::time_point now) noexcept;
  void schedule_health(std::size_t i) noexcept { health_next_ = i; }
  [[nodiscard]] bool health_due() const noexcept { return health_due_; }

  // The first servo whose alert waits for its error bits (kNone: none), and their reply.
  [[nodiscard]] std::size_t alerted_servo() const noexcept {
    for (std::size_t i = 0; i < servos_; ++i) {
      if (alert_[i]) return i;
    }
    return kNone;
  }
  void hardware_error_read(std::size_t i, std::uint8_t bits) noexcept;
  // The first servo with a latched or alerted hardware error (kNone: none), and its bits.
  [[nodiscard]] std::size_t erring_servo() const noexcept;
  [[nodiscard]] std::uint8_t hardware_error(std::size_t i) const noexcept { return known_[i]; }

  [[nodiscard]] int consecutive_failures() const noexcept { return consecutive_failures_; }
  [[nodiscard]] int misses(std::size_t i) const noexcept { return misses_[i]; }
  // [s] since servo i last answered (1e9: never).
  [[nodiscard]] double silent_for(std::size_t i, Clock::time_point now) const noexcept;
  [[nodiscard]] std::uint64_t health_every() const noexcept { return health_every_; }
  // Responding, misses, hardware errors, voltage, temperature and the state's age into `s`.
  void publish(StateSnapshot& s) const noexcept;

 private:
  std::size_t servos_;
  ServoMask in_read_;
  int failures_to_fault_;
  double silence_to_fault_;               // [s]
  std::array<int, kMaxServos> misses_{};  // consecutive reads each servo missed
  std::array<Clock::time_point, kMaxServos> last_fresh_{};
  int consecutive_failures_ = 0;  // the worst servo's misses
  double age_ = 0;                // [s] since the oldest servo's last answer
  std::array<bool, kMaxServos> responding_{};
  std::array<std::uint8_t, kMaxServos> known_{};     // latched hardware error bits
  std::array<bool, kMaxServos> alert_{};             // alert bit seen, the error bits not read yet
  std::array<std::uint16_t, kMaxServos> voltage_{};  // [0.1 V], 0 = not read yet
  std::array<std::uint8_t, kMaxServos> temperature_{};  // [deg C], 0 = not read yet
  std::uint64_t cycles_ = 0;
  std::uint64_t health_every_ = 1;  // cycles between health reads (ten a second)
  std::size_t health_next_ = 0;     // servo whose voltage and temperature are read next
  bool health_due_ = false;
};

}  // namespace armlab::controller
