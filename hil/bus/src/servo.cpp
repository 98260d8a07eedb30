#include "armlab/hil/servo.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "armlab/dxl/packet.hpp"

namespace armlab::hil {

namespace reg = dxl::reg;
using dxl::StatusError;

namespace {

constexpr double kInfinity = 1e30;
constexpr double kPulsePerRad = 1.0 / kRadPerCount;
// In-position window of Moving Status bit 0 and the following-error window of bit 3 [pulse].
constexpr double kInPositionWindow = 2.0;
constexpr double kFollowingErrorWindow = 128.0;

bool is_position_mode(dxl::OperatingMode m) {
  return m == dxl::OperatingMode::kPosition || m == dxl::OperatingMode::kExtendedPosition ||
         m == dxl::OperatingMode::kCurrentBasedPosition;
}

}  // namespace

EmulatedServo::EmulatedServo(const ServoConfig& config, const BusConfig& bus, InitialState initial)
    : config_(config) {
  load_defaults(true, true, false, false);
  set_value(reg::kId, config.id);
  set_value(reg::kBaudRate, dxl::baud_register_from_rate(bus.baud_rate));
  if (initial == InitialState::kConfigured) {
    set_value(reg::kReturnDelayTime, bus.return_delay_time);
    set_value(reg::kDriveMode, config.drive_mode);
    set_value(reg::kOperatingMode, static_cast<std::uint8_t>(config.operating_mode));
    set_value(reg::kSecondaryId, config.secondary_id);
    set_value(reg::kVelocityLimit, bus.velocity_limit);
  }
}

std::int64_t EmulatedServo::value(std::uint16_t address) const noexcept {
  const dxl::ControlItem* item = dxl::find_item(model(), address);
  if (item == nullptr) return 0;
  return dxl::get_value(std::span<const std::uint8_t>(mem_).subspan(address), item->size,
                        item->is_signed);
}

void EmulatedServo::set_value(std::uint16_t address, std::int64_t v) noexcept {
  const dxl::ControlItem* item = dxl::find_item(model(), address);
  if (item == nullptr) return;
  dxl::put_value(std::span<std::uint8_t>(mem_).subspan(address), v, item->size);
}

void EmulatedServo::load_defaults(bool eeprom, bool ram, bool keep_id, bool keep_baud) {
  const std::uint8_t id = u8(reg::kId);
  const std::uint8_t baud = u8(reg::kBaudRate);
  for (const dxl::ControlItem& item : model().items) {
    const bool is_eeprom = item.area == dxl::Area::kEeprom;
    if ((is_eeprom && eeprom) || (!is_eeprom && ram)) set_value(item.address, item.default_value);
  }
  set_value(reg::kModelNumber, model().model_number);
  set_value(reg::kFirmwareVersion, model().default_firmware);
  if (keep_id) set_value(reg::kId, id);
  if (keep_baud) set_value(reg::kBaudRate, baud);
  mem_[reg::kBackupReady] = backup_valid_ ? 1 : 0;
  if (ram) {
    // The e-manual gives no default for Goal Position: the firmware starts it where the
    // horn is, so that torque on does not move the joint.
    set_value(reg::kGoalPosition, static_cast<std::int64_t>(std::lround(present_counts_)));
  }
}

void EmulatedServo::wrap_within_one_turn() noexcept {
  // Present Position is reset to within one turn at boot, and when torque goes on or the
  // mode becomes Position (e-manual, Torque Enable and Homing Offset notes).
  const double counts = present_counts_;
  const double wrapped = counts - kCountsPerRev * std::floor(counts / kCountsPerRev);
  multi_turn_offset_ += wrapped - counts;
  present_counts_ = wrapped;
  set_value(reg::kPresentPosition, static_cast<std::int64_t>(std::lround(wrapped)));
}

dxl::StatusError EmulatedServo::check_write(std::uint16_t address,
                                            std::span<const std::uint8_t> data) const noexcept {
  if (data.empty()) return StatusError::kDataLength;
  const std::size_t end = std::size_t{address} + data.size();
  if (end > dxl::table_end(model())) return StatusError::kAccess;
  std::size_t at = address;
  while (at < end) {
    const dxl::ControlItem* item = dxl::find_item(model(), static_cast<std::uint16_t>(at));
    if (item == nullptr) {
      // Starting inside an item is a length problem; a reserved byte is an access problem.
      return dxl::item_covering(model(), static_cast<std::uint16_t>(at)) != nullptr
                 ? StatusError::kDataLength
                 : StatusError::kAccess;
    }
    if (item->access != dxl::Access::kReadWrite) return StatusError::kAccess;
    if (item->area == dxl::Area::kEeprom && torque_enabled()) return StatusError::kAccess;
    if (at + item->size > end) return StatusError::kDataLength;
    const std::int64_t v = dxl::get_value(data.subspan(at - address), item->size, item->is_signed);
    if (v < item->min || v > item->max) return StatusError::kDataRange;
    // Ranges bounded by another register (the new value of that register when the same
    // write sets it is not considered, as the firmware checks against the table).
    const auto mode = operating_mode();
    switch (item->address) {
      case reg::kGoalPosition:
        if (mode == dxl::OperatingMode::kPosition &&
            (v < value(reg::kMinPositionLimit) || v > value(reg::kMaxPositionLimit))) {
          return StatusError::kDataLimit;
        }
        break;
      case reg::kGoalVelocity:
        if (std::abs(v) > value(reg::kVelocityLimit)) return StatusError::kDataLimit;
        break;
      case reg::kGoalPwm:
        if (std::abs(v) > value(reg::kPwmLimit)) return StatusError::kDataLimit;
        break;
      case reg::kGoalCurrent:
        if (std::abs(v) > value(reg::kCurrentLimit)) return StatusError::kDataLimit;
        break;
      case reg::kOperatingMode:
        if (v != 1 && v != 3 && v != 4 && v != 16 &&
            !(model().has_current_sensing && (v == 0 || v == 5))) {
          return StatusError::kDataRange;
        }
        break;
      default:
        break;
    }
    at += item->size;
  }
  return StatusError::kNone;
}

dxl::StatusError EmulatedServo::write(std::uint16_t address, std::span<const std::uint8_t> data,
                                      double now, bool via_secondary) {
  // The Secondary ID reaches the RAM area only (e-manual, Secondary ID).
  if (via_secondary && address < reg::kTorqueEnable) return StatusError::kAccess;
  const StatusError e = check_write(address, data);
  if (e != StatusError::kNone) return e;
  apply(address, data, now);
  return StatusError::kNone;
}

void EmulatedServo::apply(std::uint16_t address, std::span<const std::uint8_t> data, double now) {
  (void)now;
  const bool torque_before = torque_enabled();
  for (std::size_t i = 0; i < data.size(); ++i) {
    const std::size_t at = address + i;
    if (at == reg::kTorqueEnable && data[i] != 0 && hardware_error() != 0 &&
        (hardware_error() & u8(reg::kShutdown)) != 0) {
      continue;  // a shutdown error keeps torque off until Reboot
    }
    mem_[at] = data[i];
  }
  const std::size_t end = std::size_t{address} + data.size();
  const auto covers = [&](std::uint16_t a) { return a >= address && a < end; };
  if (!torque_before && torque_enabled()) {
    // Torque on: the profile starts from where the horn is; Goal Position keeps its value
    // (a master writes the present position there first).
    if (operating_mode() == dxl::OperatingMode::kPosition) wrap_within_one_turn();
    restart_profile();
  }
  if (covers(reg::kGoalPosition) || covers(reg::kProfileVelocity) ||
      covers(reg::kProfileAcceleration)) {
    if ((drive_mode() & dxl::kDriveModeTorqueOnByGoalUpdate) != 0 && covers(reg::kGoalPosition) &&
        !torque_enabled() && hardware_error() == 0) {
      mem_[reg::kTorqueEnable] = 1;
      restart_profile();
    }
    profile_active_ = true;
    move_distance_ = std::abs(static_cast<double>(value(reg::kGoalPosition)) - traj_position_);
    if ((drive_mode() & dxl::kDriveModeTimeBasedProfile) != 0) plan_time_based();
    if (torque_enabled())
      mem_[reg::kMovingStatus] = static_cast<std::uint8_t>(0x02 | profile_type_);
  }
}

dxl::StatusError EmulatedServo::read(std::uint16_t address, std::uint16_t length,
                                     std::span<std::uint8_t> out) const noexcept {
  if (length == 0) return StatusError::kDataLength;
  if (std::size_t{address} + length > dxl::table_end(model()) || out.size() < length) {
    return StatusError::kAccess;
  }
  std::copy_n(mem_.begin() + address, length, out.begin());
  return StatusError::kNone;
}

dxl::StatusError EmulatedServo::register_write(std::uint16_t address,
                                               std::span<const std::uint8_t> data,
                                               bool via_secondary) {
  if (via_secondary && address < reg::kTorqueEnable) return StatusError::kAccess;
  if (data.size() > Registered{}.data.size()) return StatusError::kDataLength;
  const StatusError e = check_write(address, data);
  if (e != StatusError::kNone) return e;
  Registered r{address, static_cast<std::uint8_t>(data.size()), {}};
  std::copy(data.begin(), data.end(), r.data.begin());
  registered_ = r;
  mem_[reg::kRegisteredInstruction] = 1;
  return StatusError::kNone;
}

dxl::StatusError EmulatedServo::action(double now) {
  if (!registered_) return StatusError::kInstruction;
  const Registered r = *registered_;
  registered_.reset();
  mem_[reg::kRegisteredInstruction] = 0;
  return write(r.address, std::span<const std::uint8_t>(r.data.data(), r.length), now);
}

void EmulatedServo::reboot(double now) {
  load_defaults(false, true, true, true);
  wrap_within_one_turn();
  set_value(reg::kGoalPosition, static_cast<std::int64_t>(std::lround(present_counts_)));
  registered_.reset();
  profile_active_ = false;
  torque_applied_ = false;
  boot_time_ = now;
  spdlog::debug("servo {}: boots at t = {:.3f} s", id(), now);
}

dxl::StatusError EmulatedServo::factory_reset(dxl::FactoryResetMode mode, double now) {
  if (torque_enabled()) return StatusError::kAccess;
  const bool keep_id = mode != dxl::FactoryResetMode::kAll;
  const bool keep_baud = mode == dxl::FactoryResetMode::kAllButIdAndBaud;
  multi_turn_offset_ = 0;
  load_defaults(true, true, keep_id, keep_baud);
  registered_.reset();
  profile_active_ = false;
  boot_time_ = now;
  spdlog::debug("servo {}: factory reset ({})", id(),
                keep_baud ? "all but ID and baud rate"
                : keep_id ? "all but ID"
                          : "all");
  return StatusError::kNone;
}

dxl::StatusError EmulatedServo::clear_multi_turn() {
  // Only while stopped (Result Fail otherwise).
  if (u8(reg::kMoving) != 0) return StatusError::kResultFail;
  wrap_within_one_turn();
  return StatusError::kNone;
}

namespace {
// What Control Table Backup keeps: the EEPROM area, the gains and the profile.
bool backed_up(const dxl::ControlItem& item) {
  if (item.access != dxl::Access::kReadWrite) return false;
  if (item.area == dxl::Area::kEeprom) return true;
  switch (item.address) {
    case reg::kVelocityIGain:
    case reg::kVelocityPGain:
    case reg::kPositionDGain:
    case reg::kPositionIGain:
    case reg::kPositionPGain:
    case reg::kFeedforward2ndGain:
    case reg::kFeedforward1stGain:
    case reg::kProfileAcceleration:
    case reg::kProfileVelocity:
      return true;
    default:
      return false;
  }
}
}  // namespace

dxl::StatusError EmulatedServo::backup(bool store, double now) {
  if (torque_enabled()) return StatusError::kResultFail;
  if (store) {
    backup_ = mem_;
    backup_valid_ = true;
    mem_[reg::kBackupReady] = 1;
    return StatusError::kNone;
  }
  if (!backup_valid_) return StatusError::kResultFail;
  reboot(now);  // restoring reboots the servo; the backed-up items then come back
  for (const dxl::ControlItem& item : model().items) {
    if (backed_up(item))
      std::copy_n(backup_.begin() + item.address, item.size, mem_.begin() + item.address);
  }
  return StatusError::kNone;
}

void EmulatedServo::raise_hardware_error(std::uint8_t bits) {
  mem_[reg::kHardwareErrorStatus] = static_cast<std::uint8_t>(hardware_error() | bits);
  const bool shutdown = (bits & u8(reg::kShutdown)) != 0;
  if (shutdown) {
    mem_[reg::kTorqueEnable] = 0;
    profile_active_ = false;
  }
  spdlog::debug("servo {}: hardware error {}{}", id(), dxl::describe_hardware_error(bits),
                shutdown ? "; Shutdown turns torque off" : "");
}

double EmulatedServo::counts_from_horn(double horn_angle) const noexcept {
  const double sign = (drive_mode() & dxl::kDriveModeReverse) != 0 ? -1.0 : 1.0;
  return kCenterCount + sign * horn_angle * kPulsePerRad +
         static_cast<double>(value(reg::kHomingOffset)) + multi_turn_offset_;
}

double EmulatedServo::horn_from_counts(double counts) const noexcept {
  const double sign = (drive_mode() & dxl::kDriveModeReverse) != 0 ? -1.0 : 1.0;
  return sign *
         (counts - kCenterCount - static_cast<double>(value(reg::kHomingOffset)) -
          multi_turn_offset_) *
         kRadPerCount;
}

double EmulatedServo::velocity_limit_counts() const noexcept {
  return static_cast<double>(value(reg::kVelocityLimit)) * kRadPerSecPerVelocityUnit * kPulsePerRad;
}

void EmulatedServo::restart_profile() {
  traj_position_ = present_counts_;
  traj_velocity_ = 0;
  profile_active_ = true;
  if ((drive_mode() & dxl::kDriveModeTimeBasedProfile) != 0) plan_time_based();
}

void EmulatedServo::plan_time_based() {
  // Time-based profile: Profile Velocity is the whole move's time and Profile Acceleration
  // the time spent accelerating (at most half of it) [ms].
  const double total = static_cast<double>(value(reg::kProfileVelocity)) * 1e-3;
  const double accel =
      std::min(static_cast<double>(value(reg::kProfileAcceleration)) * 1e-3, total / 2);
  const double distance = std::abs(static_cast<double>(value(reg::kGoalPosition)) - traj_position_);
  const double vlimit = velocity_limit_counts();
  if (total <= 0) {
    plan_velocity_ = vlimit;
    plan_acceleration_ = kInfinity;
  } else {
    plan_velocity_ = std::min(distance / (total - accel), vlimit);
    plan_acceleration_ = accel > 0 ? plan_velocity_ / accel : kInfinity;
  }
  if (plan_velocity_ <= 0) plan_velocity_ = vlimit;  // already there; keep a sane bound
  profile_type_ = total <= 0 ? 0x00 : accel <= 0 ? 0x10 : (accel * 2 >= total ? 0x20 : 0x30);
}

std::optional<EmulatedServo::Drive> EmulatedServo::advance(double horn_angle, double horn_velocity,
                                                           double dt) {
  (void)horn_velocity;
  const double counts = counts_from_horn(horn_angle);
  present_counts_ = counts;
  if (!torque_enabled()) {
    torque_applied_ = false;
    profile_active_ = false;
    traj_position_ = counts;
    traj_velocity_ = 0;
    return std::nullopt;
  }
  if (!torque_applied_) restart_profile();
  torque_applied_ = true;
  const double sign = (drive_mode() & dxl::kDriveModeReverse) != 0 ? -1.0 : 1.0;
  const auto mode = operating_mode();
  if (mode == dxl::OperatingMode::kPwm) return pwm_drive(horn_angle, sign);
  if (mode == dxl::OperatingMode::kCurrent) return Drive{Drive::Kind::kHold, horn_angle, 0};
  const ProfileLimits limits = profile_limits();
  if (mode == dxl::OperatingMode::kVelocity) {
    const double goal_v =
        static_cast<double>(value(reg::kGoalVelocity)) * kRadPerSecPerVelocityUnit * kPulsePerRad;
    const double dv = std::clamp(goal_v - traj_velocity_, -limits.amax * dt, limits.amax * dt);
    traj_velocity_ += dv;
    traj_position_ = counts;
    mem_[reg::kMovingStatus] = 0;
    return Drive{Drive::Kind::kVelocity, horn_angle, sign * traj_velocity_ * kRadPerCount};
  }
  if (profile_active_) advance_trapezoid(limits, dt);
  return Drive{Drive::Kind::kPosition, horn_from_counts(traj_position_),
               sign * traj_velocity_ * kRadPerCount};
}

EmulatedServo::Drive EmulatedServo::pwm_drive(double horn_angle, double sign) const noexcept {
  const double pwm_limit = std::max<double>(1.0, static_cast<double>(value(reg::kPwmLimit)));
  const double duty = std::clamp(static_cast<double>(value(reg::kGoalPwm)) / 885.0, -1.0, 1.0) *
                      std::min(1.0, pwm_limit / 885.0);
  return Drive{Drive::Kind::kPwm, horn_angle, sign * duty * model().no_load_speed};
}

EmulatedServo::ProfileLimits EmulatedServo::profile_limits() noexcept {
  // Velocity-based profile limits, or the time-based plan [pulse/s, pulse/s^2].
  ProfileLimits l;
  const double vlimit = velocity_limit_counts();
  if ((drive_mode() & dxl::kDriveModeTimeBasedProfile) != 0) {
    l.vmax = plan_velocity_;
    l.amax = plan_acceleration_;
  } else {
    const double pv = static_cast<double>(value(reg::kProfileVelocity)) *
                      kRadPerSecPerVelocityUnit * kPulsePerRad;
    const double pa = static_cast<double>(value(reg::kProfileAcceleration)) *
                      kRadPerSec2PerAccelUnit * kPulsePerRad;
    l.vmax = pv > 0 ? std::min(pv, vlimit) : vlimit;
    l.amax = pa > 0 ? pa : kInfinity;
    const bool pv0 = value(reg::kProfileVelocity) == 0;
    const bool pa0 = value(reg::kProfileAcceleration) == 0;
    profile_type_ = pv0 ? 0x00 : pa0 ? 0x10 : 0x30;
    if (profile_type_ == 0x30 && move_distance_ < l.vmax * l.vmax / l.amax)
      profile_type_ = 0x20;  // too short to cruise
  }
  l.vmax = std::min(l.vmax, model().no_load_speed * kPulsePerRad);
  return l;
}

void EmulatedServo::advance_trapezoid(const ProfileLimits& l, double dt) noexcept {
  // Position modes: advance the trapezoid toward Goal Position from the profile state.
  const double d = static_cast<double>(value(reg::kGoalPosition)) - traj_position_;
  const double stop_speed = l.amax >= kInfinity ? kInfinity : std::sqrt(2.0 * l.amax * std::abs(d));
  const double want = std::copysign(std::min(l.vmax, stop_speed), d);
  const double dv = l.amax >= kInfinity
                        ? want - traj_velocity_
                        : std::clamp(want - traj_velocity_, -l.amax * dt, l.amax * dt);
  const double v_next = traj_velocity_ + dv;
  double step = 0.5 * (traj_velocity_ + v_next) * dt;
  traj_velocity_ = v_next;
  if (std::abs(step) >= std::abs(d) ||
      (std::abs(d) < 0.5 && std::abs(traj_velocity_) <= l.amax * dt * 2)) {
    step = d;  // arrived: stop on the goal
    traj_velocity_ = 0;
    profile_active_ = false;
  }
  traj_position_ += step;
}

void EmulatedServo::update_present(double horn_angle, double horn_velocity, double effort,
                                   double now) {
  const double sign = (drive_mode() & dxl::kDriveModeReverse) != 0 ? -1.0 : 1.0;
  present_counts_ = counts_from_horn(horn_angle);
  const double velocity_units = sign * horn_velocity / kRadPerSecPerVelocityUnit;
  set_value(reg::kPresentPosition, static_cast<std::int64_t>(std::lround(present_counts_)));
  set_value(reg::kPresentVelocity, static_cast<std::int64_t>(std::lround(velocity_units)));
  const double e = std::clamp(effort * sign, -1.0, 1.0);
  if (model().has_current_sensing) {
    // XM430-W350 stall current is about 2.3 A at 12 V; Present Current unit 2.69 mA.
    set_value(reg::kPresentCurrent, static_cast<std::int64_t>(std::lround(e * 2300.0 / 2.69)));
  } else {
    set_value(reg::kPresentCurrent, static_cast<std::int64_t>(std::lround(e * 1000.0)));  // 0.1 %
  }
  const bool pwm_mode = operating_mode() == dxl::OperatingMode::kPwm;
  set_value(reg::kPresentPwm, torque_enabled()
                                  ? (pwm_mode ? value(reg::kGoalPwm)
                                              : static_cast<std::int64_t>(std::lround(e * 885.0)))
                                  : 0);
  // Moving is 1 while a profile runs, whatever the speed, or above Moving Threshold.
  const bool moving =
      std::abs(velocity_units) > static_cast<double>(value(reg::kMovingThreshold)) ||
      (torque_enabled() && profile_active_ && is_position_mode(operating_mode()));
  mem_[reg::kMoving] = moving ? 1 : 0;
  std::uint8_t status = 0;
  if (torque_enabled() && is_position_mode(operating_mode())) {
    const double goal = static_cast<double>(value(reg::kGoalPosition));
    if (!profile_active_ && std::abs(goal - present_counts_) <= kInPositionWindow) status |= 0x01;
    if (profile_active_) status |= 0x02;
    if (std::abs(traj_position_ - present_counts_) > kFollowingErrorWindow) status |= 0x08;
    status = static_cast<std::uint8_t>(status | profile_type_);
  }
  mem_[reg::kMovingStatus] = status;
  set_value(reg::kVelocityTrajectory,
            static_cast<std::int64_t>(
                std::lround(traj_velocity_ * kRadPerCount / kRadPerSecPerVelocityUnit)));
  set_value(reg::kPositionTrajectory, static_cast<std::int64_t>(std::lround(traj_position_)));
  const double uptime_ms = (now - boot_time_) * 1000.0;
  set_value(reg::kRealtimeTick,
            static_cast<std::int64_t>(std::fmod(std::max(0.0, uptime_ms), 32768.0)));
  // A little heating with effort: 30 deg C idle, up to about 60 at sustained stall.
  set_value(reg::kPresentTemperature, static_cast<std::int64_t>(std::lround(30.0 + 30.0 * e * e)));
  set_value(reg::kPresentInputVoltage, 120);  // 12.0 V supply
}

}  // namespace armlab::hil
