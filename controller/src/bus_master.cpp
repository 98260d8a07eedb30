#include "armlab/controller/bus_master.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <thread>

#include "armlab/common/error.hpp"
#include "armlab/dxl/control_table.hpp"

namespace armlab::controller {

namespace reg = dxl::reg;

namespace {
constexpr std::uint16_t kReadAddress = reg::kPresentCurrent;  // 126: current, velocity, position
constexpr std::uint16_t kReadLength = 10;
// Setup exchanges are outside the loop: a servo answers within a millisecond, but a busy
// adapter or emulator may take longer, and a generous wait costs time only when a servo is
// really absent.
constexpr auto kSetupTimeout = std::chrono::milliseconds(50);
constexpr int kSetupAttempts = 5;
}  // namespace

BusMaster::BusMaster(BusPort& port, const ArmConfig& config) : config_(config), port_(port) {
  if (config.servos.size() > kMaxServos) {
    throw ConfigError("the controller drives at most " + std::to_string(kMaxServos) +
                      " servos, the arm has " + std::to_string(config.servos.size()));
  }
  servo_count_ = config.servos.size();
  for (std::size_t i = 0; i < servo_count_; ++i) ids_[i] = config.servos[i].id;
  arm_joints_ = config.arm_joint_count();
  for (std::size_t j = 0; j < config.joints.size(); ++j) {
    const std::uint8_t driver = config.joints[j].servo_ids.front();
    for (std::size_t i = 0; i < servo_count_; ++i) {
      if (ids_[i] == driver) joint_servo_[j] = i;
    }
  }
  // The state read covers the servos that drive a joint; a shadow's position and current
  // add nothing (it follows its primary's goals), so it is watched through health reads.
  for (std::size_t i = 0; i < servo_count_; ++i) {
    for (std::size_t j = 0; j < config.joints.size(); ++j) {
      if (joint_servo_[j] == i) {
        in_cycle_[i] = true;
        cycle_index_[cycle_count_] = i;
        cycle_ids_[cycle_count_++] = ids_[i];
        break;
      }
    }
  }
  // Bus time of each exchange, from the packets themselves.
  const std::size_t read = dxl::encode_fast_sync_read(
      kReadAddress, kReadLength, std::span<const std::uint8_t>(cycle_ids_.data(), cycle_count_),
      tx_.storage());
  const std::size_t read_reply = dxl::kPrefixSize + 1 + cycle_count_ * (kReadLength + 4);
  wire_.state_read = wire(read + read_reply, 1);
  std::array<std::int32_t, kMaxServos> goals{};
  wire_.goal_write = wire(encode_goals(goals, 0, true), 0);
  wire_.arm_goal_write = wire(encode_goals(goals, 0, false), 0);
  wire_.torque_write = wire(dxl::kPrefixSize + 2 + 3 + 2 * servo_count_ + 2, 0);
  // A one-register write (or a read of up to 4 bytes) and its status.
  wire_.small_exchange = wire(dxl::kPrefixSize + 2 + 2 + 4 + 2 + dxl::kPrefixSize + 2 + 4 + 2, 1);
}

std::chrono::nanoseconds BusMaster::wire(std::size_t bytes, std::size_t replies) const noexcept {
  // 10 bits a byte (8N1), plus Return Delay Time (2 us units) before each status.
  const double seconds = static_cast<double>(bytes) * 10.0 / config_.bus.baud_rate +
                         static_cast<double>(replies) * config_.bus.return_delay_time * 2e-6;
  return std::chrono::nanoseconds(static_cast<std::int64_t>(std::ceil(seconds * 1e9)));
}

BusMaster::Clock::time_point BusMaster::reply_deadline(std::size_t bytes,
                                                       Clock::time_point cap) const noexcept {
  return std::min(cap, Clock::now() + reply_timeout(bytes));
}

namespace {
// A port that is never used: the exchanges' sizes do not depend on it.
struct UnusedPort final : BusPort {
  bool write(std::span<const std::uint8_t>, Clock::time_point) noexcept override { return false; }
  long read(std::span<std::uint8_t>, std::chrono::microseconds) noexcept override { return -1; }
  void flush_input() noexcept override {}
};
}  // namespace

double max_loop_rate(const ArmConfig& config) {
  UnusedPort unused;
  const BusMaster bus(unused, config);
  const auto& w = bus.wire_times();
  return 1e9 / static_cast<double>((w.state_read + w.goal_write).count());
}

std::string rate_limit_error(const ArmConfig& config, double rate, const std::string& what) {
  const double limit = max_loop_rate(config);
  if (rate <= limit) return "";
  UnusedPort unused;
  const BusMaster bus(unused, config);
  std::size_t read = 0;
  for (std::size_t i = 0; i < bus.servo_count(); ++i) read += bus.read_each_cycle(i) ? 1 : 0;
  char text[256];
  std::snprintf(text, sizeof text,
                "%s %.0f Hz is above what the bus carries: at %u bit/s a cycle's state read of %zu "
                "servos and its goal write take %.2f ms, so at most %.0f Hz",
                what.c_str(), rate, config.bus.baud_rate, read, 1000.0 / limit, std::floor(limit));
  return text;
}

std::chrono::microseconds BusMaster::reply_timeout(std::size_t reply_bytes) const noexcept {
  const double wire = static_cast<double>(reply_bytes) * 10.0 / config_.bus.baud_rate;
  return std::chrono::microseconds(
      static_cast<long>((wire + config_.controller.read_timeout) * 1e6));
}

bool BusMaster::setup_register(std::uint8_t id, std::uint16_t address, std::int64_t value,
                               std::size_t size) {
  std::array<std::uint8_t, 4> data{};
  dxl::put_value(data, value, size);
  const std::size_t n = dxl::encode_write(
      id, address, std::span<const std::uint8_t>(data.data(), size), tx_.storage());
  for (int attempt = 0; attempt < kSetupAttempts; ++attempt) {
    if (port_.transact(std::span<const std::uint8_t>(tx_.data(), n), id, status_,
                       std::max<std::chrono::microseconds>(reply_timeout(11), kSetupTimeout)) ==
        RxResult::kOk) {
      const auto e = dxl::decode_status_error(status_.error);
      if (!e.ok()) {
        const dxl::ControlItem* item = dxl::find_item(*config_.servo(id)->model, address);
        throw Error(
            "servo " + std::to_string(id) + ": writing " + std::to_string(value) + " to " +
            (item != nullptr ? std::string(item->name) : "address " + std::to_string(address)) +
            " (" + std::to_string(address) +
            ") failed: " + dxl::describe_status_error(status_.error));
      }
      return true;
    }
  }
  return false;
}

void BusMaster::configure(int ping_retries) {
  for (std::size_t i = 0; i < servo_count_; ++i) {
    const ServoConfig& sc = config_.servos[i];
    const std::size_t n = dxl::encode_ping(sc.id, tx_.storage());
    bool answered = false;
    for (int attempt = 0; attempt <= ping_retries && !answered; ++attempt) {
      answered = port_.transact(std::span<const std::uint8_t>(tx_.data(), n), sc.id, status_,
                                std::max<std::chrono::microseconds>(
                                    reply_timeout(14), kSetupTimeout)) == RxResult::kOk &&
                 status_.params().size() >= 3;
      if (!answered) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (!answered) {
      throw Error("servo " + std::to_string(sc.id) + " (" + sc.name +
                  ") did not answer a ping after " + std::to_string(ping_retries + 1) +
                  " tries at " + std::to_string(config_.bus.baud_rate) + " bit/s");
    }
    const std::uint16_t model = dxl::get_u16(status_.params(), 0);
    if (model != sc.model->model_number) {
      const dxl::ModelInfo* found = dxl::find_model(model);
      throw Error("servo " + std::to_string(sc.id) + " (" + sc.name + "): expected " +
                  std::string(sc.model->name) + " (model " +
                  std::to_string(sc.model->model_number) + "), found " +
                  (found != nullptr
                       ? std::string(found->name) + " (model " + std::to_string(model) + ")"
                       : "model " + std::to_string(model)));
    }
    if (status_.params()[2] < 45) {
      use_fast_ = false;  // Fast Sync Read needs firmware 45
      fast_capable_ = false;
    }
  }
  // Torque off everywhere, then the EEPROM and profile registers.
  for (std::size_t i = 0; i < servo_count_; ++i) {
    const ServoConfig& sc = config_.servos[i];
    const auto check = [&](bool ok, const char* what) {
      if (!ok)
        throw Error("servo " + std::to_string(sc.id) + " (" + sc.name +
                    "): no answer while writing " + what);
    };
    check(setup_register(sc.id, reg::kTorqueEnable, 0, 1), "Torque Enable");
    check(setup_register(sc.id, reg::kReturnDelayTime, config_.bus.return_delay_time, 1),
          "Return Delay Time");
    // Velocity-based profile with both values 0: the servo follows each goal at once; the
    // controller's interpolation shapes the motion.
    check(
        setup_register(sc.id, reg::kDriveMode, sc.drive_mode & ~dxl::kDriveModeTimeBasedProfile, 1),
        "Drive Mode");
    check(
        setup_register(sc.id, reg::kOperatingMode, static_cast<std::uint8_t>(sc.operating_mode), 1),
        "Operating Mode");
    check(setup_register(sc.id, reg::kSecondaryId, sc.secondary_id, 1), "Secondary ID");
    check(setup_register(sc.id, reg::kVelocityLimit, config_.bus.velocity_limit, 4),
          "Velocity Limit");
    check(setup_register(sc.id, reg::kProfileAcceleration, 0, 4), "Profile Acceleration");
    check(setup_register(sc.id, reg::kProfileVelocity, 0, 4), "Profile Velocity");
  }
}

bool BusMaster::fast_read(std::span<ServoReading> out, Clock::time_point cap) noexcept {
  const std::size_t n = dxl::encode_fast_sync_read(
      kReadAddress, kReadLength, std::span<const std::uint8_t>(cycle_ids_.data(), cycle_count_),
      tx_.storage());
  if (!port_.send(std::span<const std::uint8_t>(tx_.data(), n), cap)) return false;
  const std::size_t reply = dxl::kPrefixSize + 1 + cycle_count_ * (kReadLength + 4);
  const auto deadline = reply_deadline(n + reply, cap);
  std::array<std::uint16_t, kMaxServos> lengths{};
  for (std::size_t i = 0; i < cycle_count_; ++i) lengths[i] = kReadLength;
  for (;;) {
    if (port_.receive(status_, deadline, reply) != RxResult::kOk) return false;
    if (status_.id != dxl::kBroadcastId) continue;
    bool all = true;
    const bool shaped = dxl::for_each_fast_slot(
        status_.view(), std::span<const std::uint16_t>(lengths.data(), cycle_count_),
        [&](std::size_t k, std::uint8_t id, std::uint8_t err, std::span<const std::uint8_t> d,
            bool crc_ok) {
          if (!crc_ok || id != cycle_ids_[k]) {
            all = false;
            return;
          }
          ServoReading& r = out[cycle_index_[k]];
          r.fresh = true;
          r.error = err;
          r.current = static_cast<std::int16_t>(dxl::get_u16(d, 0));
          r.velocity = static_cast<std::int32_t>(dxl::get_u32(d, 2));
          r.position = static_cast<std::int32_t>(dxl::get_u32(d, 6));
        });
    return shaped && all;
  }
}

bool BusMaster::sync_read(std::span<ServoReading> out, Clock::time_point cap) noexcept {
  const std::size_t n = dxl::encode_sync_read(
      kReadAddress, kReadLength, std::span<const std::uint8_t>(cycle_ids_.data(), cycle_count_),
      tx_.storage());
  if (!port_.send(std::span<const std::uint8_t>(tx_.data(), n), cap)) return false;
  const std::size_t each =
      dxl::kPrefixSize + 2 + kReadLength + 2;  // INST ERR DATA CRC after the prefix
  const auto deadline = reply_deadline(n + cycle_count_ * each, cap);
  std::size_t got = 0;
  while (got < cycle_count_) {
    if (port_.receive(status_, deadline, cycle_count_ * each) != RxResult::kOk) break;
    for (std::size_t k = 0; k < cycle_count_; ++k) {
      if (cycle_ids_[k] != status_.id || status_.params().size() != kReadLength) continue;
      const auto d = status_.params();
      ServoReading& r = out[cycle_index_[k]];
      if (!r.fresh) ++got;
      r.fresh = true;
      r.error = status_.error;
      r.current = static_cast<std::int16_t>(dxl::get_u16(d, 0));
      r.velocity = static_cast<std::int32_t>(dxl::get_u32(d, 2));
      r.position = static_cast<std::int32_t>(dxl::get_u32(d, 6));
    }
  }
  return got == cycle_count_;
}

bool BusMaster::read_state(std::span<ServoReading> out, Clock::time_point deadline) noexcept {
  ++stats_.reads;
  for (std::size_t k = 0; k < servo_count_; ++k) out[k].fresh = false;
  bool ok = false;
  if (use_fast_) {
    ok = fast_read(out, deadline);
    if (ok) {
      fast_failures_ = 0;
    } else if (++fast_failures_ >= config_.controller.fast_read_failures_to_fallback) {
      use_fast_ = false;
      ++stats_.fast_read_fallbacks;
    }
  } else {
    ok = sync_read(out, deadline);
    // Try the Fast form again now and then: the failures may have been passing noise.
    if (++slow_reads_ >= kFastRetryInterval) {
      slow_reads_ = 0;
      fast_failures_ = 0;
      use_fast_ = fast_capable_;
    }
  }
  if (!ok) {
    ++stats_.read_failures;
    for (std::size_t k = 0; k < cycle_count_; ++k) {
      if (!out[cycle_index_[k]].fresh) ++stats_.servo_timeouts;
    }
  }
  return ok;
}

std::size_t BusMaster::encode_goals(std::span<const std::int32_t> joint_goal_counts,
                                    std::int16_t gripper_pwm, bool with_gripper) noexcept {
  // Goal Position of the arm joints in one Sync Write (same address and size for each), then
  // the gripper's Goal PWM in a second one when it is due.
  std::array<std::uint8_t, kMaxServos * 4> data{};
  std::array<std::uint8_t, kMaxServos> ids{};
  std::size_t n = 0;
  for (std::size_t j = 0; j < arm_joints_ && j < joint_goal_counts.size(); ++j) {
    dxl::put_u32(std::span<std::uint8_t>(data.data() + 4 * n, 4), 0,
                 static_cast<std::uint32_t>(joint_goal_counts[j]));
    ids[n++] = ids_[joint_servo_[j]];
  }
  const auto out = tx_.storage();
  std::size_t len =
      dxl::encode_sync_write(reg::kGoalPosition, 4, std::span<const std::uint8_t>(ids.data(), n),
                             std::span<const std::uint8_t>(data.data(), 4 * n), out);
  if (len == 0 || !with_gripper) return len;
  std::array<std::uint8_t, 2> pwm{};
  dxl::put_u16(pwm, 0, static_cast<std::uint16_t>(gripper_pwm));
  const std::uint8_t gripper = ids_[joint_servo_[arm_joints_]];
  const std::size_t more =
      dxl::encode_sync_write(reg::kGoalPwm, 2, std::span<const std::uint8_t>(&gripper, 1),
                             std::span<const std::uint8_t>(pwm.data(), 2), out.subspan(len));
  return more == 0 ? 0 : len + more;
}

bool BusMaster::write_goals(std::span<const std::int32_t> joint_goal_counts,
                            std::int16_t gripper_pwm, Clock::time_point deadline) noexcept {
  // The gripper's PWM goes when it changed, and now and then in case a write was lost.
  const bool with_gripper =
      !pwm_written_ || gripper_pwm != last_pwm_ || ++cycles_since_pwm_ >= kPwmRefreshInterval;
  const std::size_t len = encode_goals(joint_goal_counts, gripper_pwm, with_gripper);
  const bool ok =
      len > 0 && port_.port().write(std::span<const std::uint8_t>(tx_.data(), len), deadline);
  if (!ok) ++stats_.write_failures;
  if (with_gripper) {
    pwm_written_ = ok;
    last_pwm_ = gripper_pwm;
    cycles_since_pwm_ = 0;
  }
  return ok;
}

bool BusMaster::set_torque(bool enable, Clock::time_point deadline) noexcept {
  std::array<std::uint8_t, kMaxServos> data{};
  for (std::size_t i = 0; i < servo_count_; ++i) data[i] = enable ? 1 : 0;
  const std::size_t len = dxl::encode_sync_write(
      reg::kTorqueEnable, 1, std::span<const std::uint8_t>(ids_.data(), servo_count_),
      std::span<const std::uint8_t>(data.data(), servo_count_), tx_.storage());
  return len > 0 && port_.port().write(std::span<const std::uint8_t>(tx_.data(), len), deadline);
}

bool BusMaster::write_register(std::size_t index, std::uint16_t address, std::int64_t value,
                               std::size_t size, Clock::time_point deadline) noexcept {
  std::array<std::uint8_t, 4> data{};
  dxl::put_value(data, value, size);
  const std::size_t n = dxl::encode_write(
      ids_[index], address, std::span<const std::uint8_t>(data.data(), size), tx_.storage());
  constexpr std::size_t kReply = dxl::kPrefixSize + 2 + 2;
  return port_.transact_until(std::span<const std::uint8_t>(tx_.data(), n), ids_[index], status_,
                              reply_deadline(n + kReply, deadline), kReply) == RxResult::kOk &&
         dxl::decode_status_error(status_.error).ok();
}

bool BusMaster::read_hardware_error(std::size_t index, std::uint8_t& bits,
                                    Clock::time_point deadline) noexcept {
  const std::size_t n = dxl::encode_read(ids_[index], reg::kHardwareErrorStatus, 1, tx_.storage());
  constexpr std::size_t kReply = dxl::kPrefixSize + 2 + 1 + 2;
  if (port_.transact_until(std::span<const std::uint8_t>(tx_.data(), n), ids_[index], status_,
                           reply_deadline(n + kReply, deadline), kReply) != RxResult::kOk ||
      status_.params().size() != 1) {
    return false;
  }
  bits = status_.params()[0];
  return true;
}

bool BusMaster::read_health(std::size_t index, std::uint16_t& voltage, std::uint8_t& temperature,
                            std::uint8_t& error, Clock::time_point deadline) noexcept {
  const std::size_t n = dxl::encode_read(ids_[index], reg::kPresentInputVoltage, 3, tx_.storage());
  constexpr std::size_t kReply = dxl::kPrefixSize + 2 + 3 + 2;
  if (port_.transact_until(std::span<const std::uint8_t>(tx_.data(), n), ids_[index], status_,
                           reply_deadline(n + kReply, deadline), kReply) != RxResult::kOk ||
      status_.params().size() != 3) {
    return false;
  }
  voltage = dxl::get_u16(status_.params(), 0);
  temperature = status_.params()[2];
  error = status_.error;
  return true;
}

bool BusMaster::reboot(std::size_t index, Clock::time_point deadline) noexcept {
  const std::size_t n = dxl::encode_reboot(ids_[index], tx_.storage());
  constexpr std::size_t kReply = dxl::kPrefixSize + 2 + 2;
  return port_.transact_until(std::span<const std::uint8_t>(tx_.data(), n), ids_[index], status_,
                              reply_deadline(n + kReply, deadline), kReply) == RxResult::kOk;
}

}  // namespace armlab::controller
