// One emulated X-series servo: its control table (EEPROM and RAM, with the firmware's
// access and range rules) and its motion profile generator.
//
// Lifecycle, as the firmware has it: after power-on or Reboot the RAM holds its defaults
// and torque is off (the horn is free; the joint rests or is moved by hand). Torque Enable
// = 1 locks the EEPROM area and drives the horn toward Goal Position through the profile
// (position modes), toward Goal Velocity (velocity mode) or at Goal PWM (PWM mode). A
// hardware error latches in Hardware Error Status, sets the alert bit in every status
// packet, and turns torque off where Shutdown selects the error; only Reboot clears it.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>

#include "armlab/common/arm_config.hpp"
#include "armlab/dxl/control_table.hpp"
#include "armlab/dxl/protocol.hpp"

namespace armlab::hil {

// Which registers the emulator starts with.
enum class InitialState : std::uint8_t {
  kFactory,     // e-manual defaults except ID and Baud Rate (already set on the bus)
  kConfigured,  // plus the arm description's drive mode, operating mode, secondary ID,
                // return delay and velocity limit, as a configured arm keeps in EEPROM
};

class EmulatedServo {
 public:
  EmulatedServo(const ServoConfig& config, const BusConfig& bus, InitialState initial);

  [[nodiscard]] std::uint8_t id() const noexcept { return u8(dxl::reg::kId); }
  [[nodiscard]] std::uint8_t secondary_id() const noexcept { return u8(dxl::reg::kSecondaryId); }
  [[nodiscard]] const ServoConfig& config() const noexcept { return config_; }
  [[nodiscard]] const dxl::ModelInfo& model() const noexcept { return *config_.model; }
  [[nodiscard]] std::uint8_t status_return_level() const noexcept {
    return u8(dxl::reg::kStatusReturnLevel);
  }
  [[nodiscard]] double return_delay() const noexcept {  // [s]
    return u8(dxl::reg::kReturnDelayTime) * 2e-6;
  }
  [[nodiscard]] std::uint32_t baud_rate() const noexcept {
    return dxl::baud_rate_from_register(u8(dxl::reg::kBaudRate));
  }
  [[nodiscard]] bool torque_enabled() const noexcept { return u8(dxl::reg::kTorqueEnable) != 0; }
  [[nodiscard]] dxl::OperatingMode operating_mode() const noexcept {
    return static_cast<dxl::OperatingMode>(u8(dxl::reg::kOperatingMode));
  }
  [[nodiscard]] std::uint8_t drive_mode() const noexcept { return u8(dxl::reg::kDriveMode); }
  [[nodiscard]] std::uint8_t hardware_error() const noexcept {
    return u8(dxl::reg::kHardwareErrorStatus);
  }
  // The status byte this servo puts in a status packet along with `error`.
  [[nodiscard]] std::uint8_t status_byte(dxl::StatusError error) const noexcept {
    return dxl::encode_status_error(error, hardware_error() != 0);
  }

  // --- register access, as instructions do it ---------------------------------------------
  // Checks a write without applying it (used for Reg Write and before Sync/Bulk Write).
  [[nodiscard]] dxl::StatusError check_write(std::uint16_t address,
                                             std::span<const std::uint8_t> data) const noexcept;
  // Checks, then applies with the firmware's side effects. Returns the status error.
  // `via_secondary`: the write came through the Secondary ID, which reaches RAM only.
  dxl::StatusError write(std::uint16_t address, std::span<const std::uint8_t> data, double now,
                         bool via_secondary = false);
  // Copies `length` bytes from `address`; kAccess when the range leaves the table.
  [[nodiscard]] dxl::StatusError read(std::uint16_t address, std::uint16_t length,
                                      std::span<std::uint8_t> out) const noexcept;

  // Reg Write / Action.
  dxl::StatusError register_write(std::uint16_t address, std::span<const std::uint8_t> data,
                                  bool via_secondary = false);
  [[nodiscard]] bool has_registered() const noexcept { return registered_.has_value(); }
  dxl::StatusError action(double now);

  void reboot(double now);
  dxl::StatusError factory_reset(dxl::FactoryResetMode mode, double now);
  dxl::StatusError clear_multi_turn();
  dxl::StatusError backup(bool store, double now);

  // Fault injection: latch hardware error bits as the firmware does.
  void raise_hardware_error(std::uint8_t bits);

  // --- dynamics ----------------------------------------------------------------------------
  // The horn angle this servo wants next, given the physical horn angle and velocity, after
  // advancing its profile by dt. Returns nullopt when the servo does not drive (torque off).
  struct Drive {
    enum class Kind : std::uint8_t { kPosition, kVelocity, kPwm, kHold } kind;
    double target_angle;     // [rad] horn angle the profile asks for now (position kinds)
    double target_velocity;  // [rad/s] profile velocity feed-forward, or velocity/PWM target
  };
  [[nodiscard]] std::optional<Drive> advance(double horn_angle, double horn_velocity, double dt);

  // Refreshes the read-only registers from the physical horn state; `effort` is the output
  // torque as a fraction of stall torque (-1..1).
  void update_present(double horn_angle, double horn_velocity, double effort, double now);

  // Horn angle <-> Present/Goal Position counts in this servo's frame (Drive Mode reverse,
  // Homing Offset).
  [[nodiscard]] double counts_from_horn(double horn_angle) const noexcept;
  [[nodiscard]] double horn_from_counts(double counts) const noexcept;

  [[nodiscard]] std::int64_t value(std::uint16_t address) const noexcept;

 private:
  [[nodiscard]] std::uint8_t u8(std::uint16_t address) const noexcept { return mem_[address]; }
  void set_value(std::uint16_t address, std::int64_t v) noexcept;
  void load_defaults(bool eeprom, bool ram, bool keep_id, bool keep_baud);
  void apply(std::uint16_t address, std::span<const std::uint8_t> data, double now);
  void restart_profile();
  void wrap_within_one_turn() noexcept;
  void plan_time_based();
  [[nodiscard]] double velocity_limit_counts() const noexcept;  // [pulse/s]
  // advance()'s parts: the PWM mode's drive; this cycle's profile limits (also setting the
  // profile type the Moving Status reports); one step of the position trapezoid.
  struct ProfileLimits {
    double vmax = 0;  // [pulse/s]
    double amax = 0;  // [pulse/s^2]; 1e30 (servo.cpp's kInfinity): no limit
  };
  [[nodiscard]] Drive pwm_drive(double horn_angle, double sign) const noexcept;
  [[nodiscard]] ProfileLimits profile_limits() noexcept;
  void advance_trapezoid(const ProfileLimits& limits, double dt) noexcept;

  ServoConfig config_;
  std::array<std::uint8_t, 256> mem_{};
  std::array<std::uint8_t, 256> backup_{};
  bool backup_valid_ = false;
  struct Registered {
    std::uint16_t address;
    std::uint8_t length;
    std::array<std::uint8_t, 64> data;
  };
  std::optional<Registered> registered_;

  // Profile generator state in this servo's counts.
  double traj_position_ = kCenterCount;  // [pulse]
  double traj_velocity_ = 0;             // [pulse/s]
  double plan_velocity_ = 0;             // [pulse/s] time-based profile: planned cruise
  double plan_acceleration_ = 0;         // [pulse/s^2] time-based profile: planned accel
  double move_distance_ = 0;             // [pulse] of the move the last goal started
  std::uint8_t profile_type_ = 0;        // Moving Status bits 4-5
  bool profile_active_ = false;
  bool torque_applied_ = false;   // torque was on at the last advance()
  double multi_turn_offset_ = 0;  // [pulse] removed by Clear
  double boot_time_ = 0;          // [s] emulator time of the last boot
  double present_counts_ = kCenterCount;
};

}  // namespace armlab::hil
