// The controller's side of the servo bus: startup (ping, model check, register setup) and
// the per-cycle exchange (Fast Sync Read of present current/velocity/position, falling back
// to Sync Read after repeated failures; Sync Write of goals).
//
// configure() runs before the loop and throws armlab::Error naming the servo and value.
// Everything else is called from the control cycle: no allocation, no exceptions, bounded
// waits on the port.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <string>

#include "armlab/common/arm_config.hpp"
#include "armlab/controller/packet_port.hpp"

namespace armlab::controller {

inline constexpr std::size_t kMaxServos = 16;

// One servo's latest reading.
struct ServoReading {
  bool fresh = false;         // answered in this cycle
  std::uint8_t error = 0;     // status error byte (alert bit 0x80)
  std::int16_t current = 0;   // Present Current [2.69 mA] (XM) or Present Load [0.1 %] (XL)
  std::int32_t velocity = 0;  // Present Velocity [0.229 rpm]
  std::int32_t position = 0;  // Present Position [pulse]
};

struct BusStatistics {
  std::uint64_t reads = 0;
  std::uint64_t read_failures = 0;   // cycles where some servo did not answer
  std::uint64_t servo_timeouts = 0;  // servo answers missing
  std::uint64_t fast_read_fallbacks = 0;
  std::uint64_t write_failures = 0;
};

// The highest loop rate [Hz] the bus can carry for `config` (its baud rate and servos): one
// state read and one goal write per cycle, bytes and return delays only.
[[nodiscard]] double max_loop_rate(const ArmConfig& config);
// "" when `rate` fits the bus, else why not, naming `what` (e.g. "--rate") and the limit:
// "--rate 1000 Hz is above what the bus carries: at 1000000 bit/s a cycle's state read of 6
// servos and its goal write take 1.68 ms, so at most 595 Hz".
[[nodiscard]] std::string rate_limit_error(const ArmConfig& config, double rate,
                                           const std::string& what);

class BusMaster {
 public:
  BusMaster(BusPort& port, const ArmConfig& config);

  // Pings every configured servo (with retries), checks its model, and with torque off
  // writes Return Delay Time, Drive Mode, Operating Mode, Secondary ID and the profile
  // (Profile Velocity and Acceleration 0: the servos follow the streamed goals).
  // Throws Error: "servo 4 (elbow): expected XM430-W350 (model 1020), found model 1060".
  void configure(int ping_retries = 3);

  // Every call below is made from the control cycle: no allocation, no exceptions, and no
  // wait beyond `deadline` (a point on the steady clock by which the exchange must be over;
  // the cycle gives each one what is left of its period).
  using Clock = std::chrono::steady_clock;

  // Reads the servos that drive a joint (read_each_cycle()); fills `out` (index = servo
  // index in the arm description). Returns true when all answered. A shadow servo is not
  // read: it follows its primary, and health reads watch it.
  [[nodiscard]] bool read_state(std::span<ServoReading> out, Clock::time_point deadline) noexcept;
  // Goal Position of each arm joint's driving servo (one Sync Write) and Goal PWM of the
  // gripper servo (a second one, when it changed or every 20 cycles); no reply.
  [[nodiscard]] bool write_goals(std::span<const std::int32_t> joint_goal_counts,
                                 std::int16_t gripper_pwm, Clock::time_point deadline) noexcept;
  // Torque Enable on every servo (the shadow included) in one Sync Write (no reply); goals
  // should be written first.
  [[nodiscard]] bool set_torque(bool enable, Clock::time_point deadline) noexcept;
  // Writes one register of servo `index` and waits for its status: false when it did not
  // answer or answered with an error.
  [[nodiscard]] bool write_register(std::size_t index, std::uint16_t address, std::int64_t value,
                                    std::size_t size, Clock::time_point deadline) noexcept;
  // Reads Hardware Error Status of servo `index`.
  [[nodiscard]] bool read_hardware_error(std::size_t index, std::uint8_t& bits,
                                         Clock::time_point deadline) noexcept;
  // Reboot instruction to servo `index` (answered before it restarts).
  [[nodiscard]] bool reboot(std::size_t index, Clock::time_point deadline) noexcept;
  // Reads Present Input Voltage [0.1 V] and Present Temperature [deg C] of servo `index`,
  // and the status's error byte (its alert bit).
  [[nodiscard]] bool read_health(std::size_t index, std::uint16_t& voltage,
                                 std::uint8_t& temperature, std::uint8_t& error,
                                 Clock::time_point deadline) noexcept;
  [[nodiscard]] bool read_each_cycle(std::size_t index) const noexcept { return in_cycle_[index]; }

  // Bus time of the exchanges above at the configured baud rate: the bytes both ways on the
  // wire and the servos' return delay (what the bus is busy for, without the adapter's or
  // the operating system's latency).
  struct WireTimes {
    std::chrono::nanoseconds state_read{};      // Fast Sync Read of every servo (or Sync Read)
    std::chrono::nanoseconds goal_write{};      // the goals' Sync Writes (arm, and the gripper's)
    std::chrono::nanoseconds arm_goal_write{};  // the arm's alone (the gripper's not due)
    std::chrono::nanoseconds torque_write{};
    std::chrono::nanoseconds small_exchange{};  // one register read or write and its status
  };
  [[nodiscard]] const WireTimes& wire_times() const noexcept { return wire_; }

  [[nodiscard]] const BusStatistics& statistics() const noexcept { return stats_; }
  [[nodiscard]] const dxl::ParserStats& parser_statistics() const noexcept { return port_.stats(); }
  [[nodiscard]] bool using_fast_read() const noexcept { return use_fast_; }
  [[nodiscard]] std::size_t servo_count() const noexcept { return servo_count_; }
  // Servo index of each arm joint's driving servo, and of the gripper's.
  [[nodiscard]] std::size_t joint_servo(std::size_t joint) const noexcept {
    return joint_servo_[joint];
  }

 private:
  [[nodiscard]] std::chrono::microseconds reply_timeout(std::size_t reply_bytes) const noexcept;
  // Setup: with retries and a generous wait; throws when the servo answers with an error.
  [[nodiscard]] bool setup_register(std::uint8_t id, std::uint16_t address, std::int64_t value,
                                    std::size_t size);
  [[nodiscard]] std::chrono::nanoseconds wire(std::size_t bytes,
                                              std::size_t replies) const noexcept;
  [[nodiscard]] Clock::time_point reply_deadline(std::size_t bytes,
                                                 Clock::time_point cap) const noexcept;
  [[nodiscard]] bool fast_read(std::span<ServoReading> out, Clock::time_point deadline) noexcept;
  [[nodiscard]] bool sync_read(std::span<ServoReading> out, Clock::time_point deadline) noexcept;
  [[nodiscard]] std::size_t encode_goals(std::span<const std::int32_t> joint_goal_counts,
                                         std::int16_t gripper_pwm, bool with_gripper) noexcept;

  const ArmConfig& config_;
  PacketPort port_;
  std::size_t servo_count_ = 0;
  std::array<std::uint8_t, kMaxServos> ids_{};
  std::array<std::size_t, kMaxServos> joint_servo_{};
  // The servos of the state read: their indices and IDs, in read order.
  std::array<bool, kMaxServos> in_cycle_{};
  std::array<std::size_t, kMaxServos> cycle_index_{};
  std::array<std::uint8_t, kMaxServos> cycle_ids_{};
  std::size_t cycle_count_ = 0;
  std::size_t arm_joints_ = 0;
  bool use_fast_ = true;
  bool fast_capable_ = true;  // every servo has firmware 45 or later
  int fast_failures_ = 0;
  int slow_reads_ = 0;
  static constexpr int kFastRetryInterval = 2000;  // [cycles] on Sync Read before trying Fast again
  BusStatistics stats_{};
  WireTimes wire_{};
  // The gripper's Goal PWM is written when it changes, and every kPwmRefreshInterval cycles.
  static constexpr int kPwmRefreshInterval = 20;
  bool pwm_written_ = false;
  std::int16_t last_pwm_ = 0;
  int cycles_since_pwm_ = 0;
  StatusPacket status_{};
  dxl::PacketBuffer tx_{};
};

}  // namespace armlab::controller
