#include "armlab/controller/servo_watch.hpp"

#include <algorithm>

namespace armlab::controller {

ServoWatch::ServoWatch(const ArmConfig& config, const ServoMask& in_state_read) noexcept
    : servos_(std::min(config.servos.size(), kMaxServos)),
      in_read_(in_state_read),
      failures_to_fault_(config.controller.read_failures_to_fault),
      silence_to_fault_(config.controller.read_silence_to_fault),
      health_every_(static_cast<std::uint64_t>(std::max(1.0, config.controller.rate / 10.0))) {}

double ServoWatch::silent_for(std::size_t i, Clock::time_point now) const noexcept {
  return last_fresh_[i] == Clock::time_point{}
             ? 1e9
             : std::chrono::duration<double>(now - last_fresh_[i]).count();
}

ServoWatch::Finding ServoWatch::after_read(std::span<const ServoReading> readings,
                                           Clock::time_point now, std::size_t exempt) noexcept {
  int worst_misses = 0;
  std::size_t worst = 0;
  double oldest = 0;
  for (std::size_t i = 0; i < servos_; ++i) {
    if (!in_read_[i]) continue;  // watched by the health reads
    responding_[i] = readings[i].fresh;
    if (readings[i].fresh) {
      misses_[i] = 0;
      last_fresh_[i] = now;
    } else {
      ++misses_[i];
    }
    if (i == exempt) continue;
    if (misses_[i] > worst_misses) {
      worst_misses = misses_[i];
      worst = i;
    }
    oldest = std::max(oldest, silent_for(i, now));
  }
  consecutive_failures_ = worst_misses;
  age_ = oldest;
  Finding f;
  if (consecutive_failures_ >= failures_to_fault_ && silent_for(worst, now) >= silence_to_fault_) {
    f.fault = true;
    f.reason = StateSnapshot::FaultReason::kReadFailures;
    f.servo = worst;
  }
  return f;
}

std::size_t ServoWatch::begin_health_read() noexcept {
  health_due_ = false;
  const std::size_t i = health_next_;
  health_next_ = (health_next_ + 1) % servos_;
  return i;
}

ServoWatch::Finding ServoWatch::health_read(std::size_t i, bool answered, std::uint16_t voltage,
                                            std::uint8_t temperature, std::uint8_t error,
                                            Clock::time_point now) noexcept {
  Finding f;
  if (answered) {
    if (!in_read_[i]) last_fresh_[i] = now;
    voltage_[i] = voltage;
    temperature_[i] = temperature;
    f.alert = note_status(i, error);
  }
  if (in_read_[i]) {
    // Seen answering by the state read; a lost health reply only costs time. A servo whose
    // health was never read is asked again the next cycle, so a fresh state is whole soon.
    if (!answered && voltage_[i] == 0) {
      health_next_ = i;
      health_due_ = true;
    }
    return f;
  }
  responding_[i] = answered;
  misses_[i] = answered ? 0 : misses_[i] + 1;
  if (answered) return f;
  // Unanswered (a silent servo, or a reply squeezed out by the period): asked again the next
  // cycle, and the fault comes after as many tries as a servo of the state read may miss.
  health_next_ = i;
  health_due_ = true;
  if (misses_[i] >= failures_to_fault_ && silent_for(i, now) >= silence_to_fault_) {
    f.fault = true;
    f.reason = StateSnapshot::FaultReason::kNoHealthAnswer;
    f.servo = i;
  }
  return f;
}

void ServoWatch::hardware_error_read(std::size_t i, std::uint8_t bits) noexcept {
  known_[i] = bits;
  alert_[i] = false;
}

std::size_t ServoWatch::erring_servo() const noexcept {
  for (std::size_t i = 0; i < servos_; ++i) {
    if (known_[i] != 0 || alert_[i]) return i;
  }
  return kNone;
}

void ServoWatch::publish(StateSnapshot& s) const noexcept {
  for (std::size_t i = 0; i < servos_; ++i) {
    s.responding[i] = responding_[i];
    s.misses[i] = static_cast<std::uint32_t>(misses_[i]);
    s.hardware_error[i] = known_[i];
    s.voltage[i] = voltage_[i];
    s.temperature[i] = temperature_[i];
  }
  s.age = age_;
}

}  // namespace armlab::controller
