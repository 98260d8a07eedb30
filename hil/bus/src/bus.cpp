#include "armlab/hil/bus.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "armlab/common/error.hpp"
#include "armlab/dxl/protocol.hpp"

namespace armlab::hil {

namespace {

constexpr double kTrackingTimeConstant = 4e-3;  // [s] horn following the profile
constexpr double kPwmTimeConstant = 20e-3;      // [s] speed settling under a PWM step
constexpr double kStiffness = 10.0;             // [1/rad] following error at which effort saturates

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

ServoBus::ServoBus(const ArmConfig& config, BusOptions options)
    : config_(config), options_(options) {
  joints_.resize(config_.joints.size());
  for (std::size_t j = 0; j < config_.joints.size(); ++j) joints_[j].config = &config_.joints[j];
  // The servos are set up for the line's rate (--baud), as an arm configured for it is.
  BusConfig bus = config_.bus;
  bus.baud_rate = options_.baud_rate;
  for (const ServoConfig& sc : config_.servos) {
    servos_.emplace_back(sc, bus, options_.initial_state);
    const int j = config_.joint_index(sc.joint);
    servo_joint_.push_back(static_cast<std::size_t>(j));
    // The arm is built so that the configured drive mode makes Present Position follow the
    // joint angle through the joint's direction and offset.
    const double reverse = sc.reverse() ? -1.0 : 1.0;
    servo_mount_.push_back(config_.joints[static_cast<std::size_t>(j)].direction * reverse);
    silent_.push_back(false);
  }
  // Start at the sleep pose, where an arm rests when it is powered.
  for (std::size_t j = 0; j < config_.sleep.size() && j < joints_.size(); ++j) {
    joints_[j].position = config_.sleep[j];
  }
  for (JointState& js : joints_) {
    js.position = std::clamp(js.position, js.config->lower, js.config->upper);
  }
  sample_servo_state();
  // Power on: each servo boots knowing where its horn is.
  for (EmulatedServo& s : servos_) s.reboot(0.0);
  sample_servo_state();
}

double ServoBus::wire_time(std::size_t bytes) const noexcept {
  return options_.pace ? static_cast<double>(bytes) * 10.0 / options_.baud_rate : 0.0;
}

double ServoBus::horn_angle(std::size_t i) const noexcept {
  const JointState& j = joints_[servo_joint_[i]];
  return servo_mount_[i] * (j.position - j.config->zero_offset);
}

const JointState& ServoBus::joint_of(std::size_t i) const noexcept {
  return joints_[servo_joint_[i]];
}

int ServoBus::find_servo(std::uint8_t id) const noexcept {
  for (std::size_t i = 0; i < servos_.size(); ++i) {
    if (servos_[i].id() == id) return static_cast<int>(i);
  }
  return -1;
}

bool ServoBus::hears(std::size_t i) const noexcept {
  return !silent_[i] && servos_[i].baud_rate() == options_.baud_rate;
}

void ServoBus::check_timeout(double now) {
  if (parser_.pending() > 0 && now - last_byte_time_ > options_.inter_byte_timeout) {
    spdlog::debug("bus: partial instruction of {} bytes dropped after {:.2f} ms of silence",
                  parser_.pending(), (now - last_byte_time_) * 1e3);
    parser_.reset();
    ++counters_.timeouts;
    first_byte_time_ = -1;
  }
}

void ServoBus::receive(std::span<const std::uint8_t> bytes, double now,
                       std::vector<Transmission>& out) {
  advance(now);
  check_timeout(now);
  std::vector<std::uint8_t> local(bytes.begin(), bytes.end());
  if (faults_.corrupt_instruction_fraction > 0) {
    std::uniform_real_distribution<double> u(0, 1);
    std::uniform_int_distribution<int> bit(0, 7);
    for (std::uint8_t& b : local) {
      if (u(rng_) < faults_.corrupt_instruction_fraction) {
        b = static_cast<std::uint8_t>(b ^ (1U << bit(rng_)));
        ++counters_.corrupted_bytes;
      }
    }
  }
  // Half duplex: an instruction's bytes follow the previous instruction's on the wire.
  if (parser_.pending() == 0 || first_byte_time_ < 0)
    first_byte_time_ = std::max(now, rx_busy_until_);
  double rx_cursor = first_byte_time_;
  parser_.feed(
      local,
      [&](const dxl::Packet& p) {
        const double end = std::max(now, rx_cursor + wire_time(p.raw.size()));
        rx_cursor = end;
        rx_busy_until_ = end;
        handle(p, end, out);
      },
      [&](const dxl::RejectedPacket& r) { handle_rejected(r, now, out); });
  first_byte_time_ = parser_.pending() > 0 ? now : -1;
  last_byte_time_ = now;
}

void ServoBus::advance(double now) {
  const double step = options_.physics_step;
  bool stepped = false;
  while (time_ + step <= now) {
    step_physics(step);
    time_ += step;
    stepped = true;
  }
  if (stepped) sample_servo_state();
}

void ServoBus::step_physics(double dt) {
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    JointState& js = joints_[j];
    const JointConfig& jc = *js.config;
    std::optional<EmulatedServo::Drive> drive;
    std::size_t driver = 0;
    for (std::size_t i = 0; i < servos_.size(); ++i) {
      if (servo_joint_[i] != j) continue;
      const double horn = horn_angle(i);
      const double horn_velocity = servo_mount_[i] * js.velocity;
      auto d = servos_[i].advance(horn, horn_velocity, dt);
      if (d && !drive) {
        drive = d;
        driver = i;
      }
    }
    double v = 0;
    double effort = 0;
    if (drive) {
      const double mount = servo_mount_[driver];
      const double max_speed = servos_[driver].model().no_load_speed;
      switch (drive->kind) {
        case EmulatedServo::Drive::Kind::kPosition: {
          const double target = drive->target_angle / mount + jc.zero_offset;
          const double ff = drive->target_velocity / mount;
          v = std::clamp(ff + (target - js.position) / kTrackingTimeConstant, -max_speed,
                         max_speed);
          effort = std::clamp((target - js.position) * kStiffness, -1.0, 1.0);
          break;
        }
        case EmulatedServo::Drive::Kind::kVelocity:
          v = std::clamp(drive->target_velocity / mount, -max_speed, max_speed);
          effort = std::clamp((v - js.velocity) / max_speed, -1.0, 1.0);
          break;
        case EmulatedServo::Drive::Kind::kPwm: {
          const double target_v = drive->target_velocity / mount;
          v = js.velocity + (target_v - js.velocity) * std::min(1.0, dt / kPwmTimeConstant);
          // Torque from the duty cycle less the back-EMF of the present speed.
          effort = std::clamp((target_v - v) / max_speed, -1.0, 1.0);
          break;
        }
        case EmulatedServo::Drive::Kind::kHold:
          v = 0;
          break;
      }
      js.back_driving = false;
    } else if (js.back_driving) {
      const double d = js.back_drive_target - js.position;
      const double max_step =
          js.back_drive_velocity > 0 ? js.back_drive_velocity * dt : std::abs(d);
      const double s = std::clamp(d, -max_step, max_step);
      v = s / dt;
      if (std::abs(d) <= max_step) js.back_driving = false;
    }
    double next = js.position + v * dt;
    // The joint's limits are its mechanical stops in the emulator, narrowed by what it
    // touches (fingers on a block); a servo pushing into a stop stalls there.
    double lower = jc.lower, upper = jc.upper;
    if (contact_ != nullptr) contact_->travel(j, lower, upper);
    if (next < lower || next > upper) {
      next = std::clamp(next, std::min(lower, js.position), std::max(upper, js.position));
      if (drive && drive->kind == EmulatedServo::Drive::Kind::kPwm) {
        effort = std::clamp(
            drive->target_velocity / servo_mount_[driver] / servos_[driver].model().no_load_speed,
            -1.0, 1.0);
      }
      v = 0;
    }
    js.velocity = v;
    js.position = next;
    js.effort = effort;
  }
  if (contact_ != nullptr) contact_->after_step(joints_, time_ + dt);
}

void ServoBus::sample_servo_state() {
  for (std::size_t i = 0; i < servos_.size(); ++i) {
    const JointState& js = joints_[servo_joint_[i]];
    servos_[i].update_present(horn_angle(i), servo_mount_[i] * js.velocity,
                              servo_mount_[i] * js.effort, time_);
  }
}

void ServoBus::back_drive(const std::string& joint, double position, double max_velocity) {
  const int j = config_.joint_index(joint);
  if (j < 0) {
    std::string known;
    for (const JointConfig& jc : config_.joints) known += (known.empty() ? "" : ", ") + jc.name;
    throw Error("back-drive: unknown joint '" + joint + "' (joints: " + known + ")");
  }
  JointState& js = joints_[static_cast<std::size_t>(j)];
  for (std::size_t i = 0; i < servos_.size(); ++i) {
    if (servo_joint_[i] == static_cast<std::size_t>(j) && servos_[i].torque_enabled()) {
      throw Error("back-drive " + joint + ": servo " + std::to_string(servos_[i].id()) +
                  " has torque on; a joint can be moved by hand only with torque off");
    }
  }
  if (!std::isfinite(position) || position < js.config->lower || position > js.config->upper) {
    throw Error("back-drive " + joint + ": " + fmt(position) +
                " rad is outside the joint's travel " + fmt(js.config->lower) + ".." +
                fmt(js.config->upper) + " rad");
  }
  if (!std::isfinite(max_velocity) || max_velocity < 0) {
    throw Error("back-drive " + joint + ": max_velocity " + fmt(max_velocity) +
                " rad/s must be >= 0");
  }
  spdlog::debug("back-drive {} to {} rad at up to {} rad/s", joint, position, max_velocity);
  js.back_drive_target = position;
  js.back_drive_velocity = max_velocity;
  js.back_driving = true;
}

void ServoBus::set_faults(const FaultSettings& faults) {
  const auto check = [](double v, const char* name) {
    if (!(v >= 0 && v <= 1))
      throw Error(std::string("faults: ") + name + " " + fmt(v) + " must be within 0..1");
  };
  check(faults.drop_status_fraction, "drop_status_fraction");
  check(faults.corrupt_byte_fraction, "corrupt_byte_fraction");
  check(faults.corrupt_instruction_fraction, "corrupt_instruction_fraction");
  if (!(faults.extra_delay >= 0 && faults.extra_delay < 1.0) ||
      !(faults.delay_jitter >= 0 && faults.delay_jitter < 1.0)) {
    throw Error("faults: delays must be within 0..1 s (got " + fmt(faults.extra_delay) + " s + " +
                fmt(faults.delay_jitter) + " s jitter)");
  }
  faults_ = faults;
  rng_.seed(faults.seed);
  spdlog::debug(
      "faults (seed {}): drop {} of status packets, corrupt {} of status and {} of instruction "
      "bytes, delay {} s + up to {} s",
      faults.seed, faults.drop_status_fraction, faults.corrupt_byte_fraction,
      faults.corrupt_instruction_fraction, faults.extra_delay, faults.delay_jitter);
}

void ServoBus::clear_faults() {
  faults_ = FaultSettings{};
  std::fill(silent_.begin(), silent_.end(), false);
  spdlog::debug("faults cleared");
}

void ServoBus::set_silent(std::uint8_t id, bool silent) {
  const int i = find_servo(id);
  if (i < 0) throw Error("set-silent: no servo with ID " + std::to_string(id) + " on the bus");
  silent_[static_cast<std::size_t>(i)] = silent;
  spdlog::debug("servo {} {}", id, silent ? "silent (unplugged)" : "answers again");
}

void ServoBus::inject_hardware_error(std::uint8_t id, std::uint8_t bits) {
  const int i = find_servo(id);
  if (i < 0) throw Error("hardware-error: no servo with ID " + std::to_string(id) + " on the bus");
  if (bits == 0 || (bits & ~dxl::hw_error::kAll) != 0) {
    throw Error("hardware-error: bits 0x" + [&] {
      std::ostringstream s;
      s << std::hex << int{bits};
      return s.str();
    }() + " must be a non-empty mask of 0x01, 0x04, 0x08, 0x10, 0x20");
  }
  servos_[static_cast<std::size_t>(i)].raise_hardware_error(bits);
}

}  // namespace armlab::hil
