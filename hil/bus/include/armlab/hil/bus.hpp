// The emulated servo bus: every servo of the arm description on one half-duplex line, the
// joints they drive, and the faults a real bus has. I/O free and clocked by the caller:
// receive() takes bytes with the time they arrived and returns the status packets to send,
// each with the time its first byte goes on the wire; advance() moves the physics.
//
// Timing: an instruction is complete once its last byte would have crossed the wire (when
// paced); each servo answers after its Return Delay Time, servos answering one broadcast
// read go in turn, and the slots of a Fast reply follow each other without a gap.
#pragma once

#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/dxl/parser.hpp"
#include "armlab/hil/servo.hpp"

namespace armlab::hil {

struct BusOptions {
  bool pace = false;  // account for wire time at the bus baud rate (10 bits per byte)
  std::uint32_t baud_rate = 1000000;   // [bit/s] the line's rate
  double inter_byte_timeout = 1.5e-3;  // [s] a partial instruction older than this is dropped
  InitialState initial_state = InitialState::kConfigured;
  double physics_step = 0.5e-3;  // [s]
};

struct FaultSettings {
  std::uint64_t seed = 1;
  double drop_status_fraction = 0;
  double corrupt_byte_fraction = 0;
  double corrupt_instruction_fraction = 0;
  double extra_delay = 0;   // [s]
  double delay_jitter = 0;  // [s]
};

struct BusCounters {
  std::uint64_t instructions = 0;
  std::uint64_t status_packets = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t dropped_status = 0;
  std::uint64_t corrupted_bytes = 0;
};

// Bytes to put on the wire starting at `start` [s, emulator time].
struct Transmission {
  double start = 0;
  std::vector<std::uint8_t> bytes;
};

// The physical state of one joint (shared by a servo and its shadow).
struct JointState {
  const JointConfig* config = nullptr;
  double position = 0;             // [rad]
  double velocity = 0;             // [rad/s]
  double effort = 0;               // [-1..1] output torque as a fraction of stall
  double back_drive_target = 0;    // [rad]
  double back_drive_velocity = 0;  // [rad/s], 0 = none pending
  bool back_driving = false;
};

// What the joints touch (the workspace twin: the gripper's fingers on a block). The bus
// asks it for each joint's travel before a physics step, so a servo closing the fingers on
// a block stalls there as at a mechanical stop, and tells it the joints after each step.
class JointContact {
 public:
  virtual ~JointContact() = default;
  // Narrows [lower, upper] (the joint's limits) to the travel it has now [rad].
  virtual void travel(std::size_t joint, double& lower, double& upper) const = 0;
  virtual void after_step(const std::vector<JointState>& joints, double time) = 0;
};

class ServoBus {
 public:
  ServoBus(const ArmConfig& config, BusOptions options);

  // Attaches (or, with nullptr, detaches) what the joints are in contact with. Not owned.
  void attach(JointContact* contact) noexcept { contact_ = contact; }

  // Bytes from the master, received at `now` [s]. Appends what the servos send back.
  void receive(std::span<const std::uint8_t> bytes, double now, std::vector<Transmission>& out);
  // Drops a partial instruction whose bytes stopped more than the inter-byte timeout ago.
  void check_timeout(double now);
  // Advances the physics to `now` in fixed steps.
  void advance(double now);
  [[nodiscard]] double time() const noexcept { return time_; }

  // --- control interface ---------------------------------------------------------------
  // Throws armlab::Error with a message naming the joint and the rule when refused.
  void back_drive(const std::string& joint, double position, double max_velocity);
  void set_faults(const FaultSettings& faults);
  void clear_faults();
  void set_silent(std::uint8_t id, bool silent);
  void inject_hardware_error(std::uint8_t id, std::uint8_t bits);

  [[nodiscard]] const std::vector<EmulatedServo>& servos() const noexcept { return servos_; }
  [[nodiscard]] const std::vector<JointState>& joints() const noexcept { return joints_; }
  [[nodiscard]] bool silent(std::size_t servo_index) const noexcept { return silent_[servo_index]; }
  [[nodiscard]] double horn_angle(std::size_t servo_index) const noexcept;
  [[nodiscard]] const JointState& joint_of(std::size_t servo_index) const noexcept;
  [[nodiscard]] const BusCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const dxl::ParserStats& parser_stats() const noexcept { return parser_.stats(); }
  [[nodiscard]] const BusOptions& options() const noexcept { return options_; }
  [[nodiscard]] const ArmConfig& config() const noexcept { return config_; }
  [[nodiscard]] double wire_time(std::size_t bytes) const noexcept;

 private:
  struct Pending;     // replies being assembled for one instruction
  struct Request;     // the instruction being handled: whom it addresses, its parameters
  struct ReadItem;    // one servo's part of a broadcast read
  struct ReadAnswer;  // what that servo read
  void handle(const dxl::Packet& packet, double arrival, std::vector<Transmission>& out);
  void handle_rejected(const dxl::RejectedPacket& rejected, double arrival,
                       std::vector<Transmission>& out);
  // One per instruction (family), as the e-manual describes each (bus_instructions.cpp).
  void on_ping(const Request& r, Pending& pending);
  void on_read(const Request& r, Pending& pending);
  void on_write(const Request& r, Pending& pending, bool reg_write);
  void on_action(const Request& r, Pending& pending);
  void on_factory_reset(const Request& r, Pending& pending);
  void on_reboot(const Request& r, Pending& pending);
  void on_clear(const Request& r, Pending& pending);
  void on_backup(const Request& r, Pending& pending);
  void on_broadcast_read(const Request& r, Pending& pending, dxl::Instruction inst);
  void on_sync_write(const Request& r);
  void on_bulk_write(const Request& r);
  // A broadcast read's items (false when its parameters are malformed), which servos answer
  // and the one packet of a Fast reply.
  static bool parse_read_items(std::span<const std::uint8_t> params, bool bulk,
                               std::vector<ReadItem>& items);
  [[nodiscard]] std::vector<ReadAnswer> read_answers(const std::vector<ReadItem>& items);
  void send_fast_reply(const std::vector<ReadItem>& items, const std::vector<ReadAnswer>& answers,
                       Pending& pending);
  // Servos a write-type instruction reaches: by ID, by Secondary ID, or all on broadcast.
  [[nodiscard]] std::vector<std::size_t> write_targets(std::uint8_t target) const;
  // Servos that hear `id`: the one with that ID, plus followers whose Secondary ID it is.
  [[nodiscard]] int find_servo(std::uint8_t id) const noexcept;  // by primary ID, -1 if none
  [[nodiscard]] bool hears(std::size_t index) const noexcept;
  void step_physics(double dt);
  void sample_servo_state();

  ArmConfig config_;
  BusOptions options_;
  std::vector<EmulatedServo> servos_;
  std::vector<std::size_t> servo_joint_;  // servo index -> joint index
  std::vector<double> servo_mount_;       // horn angle = mount * (joint angle - zero offset)
  std::vector<bool> silent_;
  std::vector<JointState> joints_;
  JointContact* contact_ = nullptr;
  dxl::StreamParser parser_;
  double last_byte_time_ = 0;
  double first_byte_time_ = -1;  // arrival of the first byte of the pending instruction
  double time_ = 0;
  double line_free_ = 0;      // [s] when the line is free after the last transmission
  double rx_busy_until_ = 0;  // [s] when the last instruction's bytes have crossed the wire
  FaultSettings faults_;
  std::mt19937_64 rng_{1};
  BusCounters counters_;
};

}  // namespace armlab::hil
