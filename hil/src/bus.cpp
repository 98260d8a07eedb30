#include "armlab/hil/bus.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "armlab/common/error.hpp"
#include "armlab/dxl/packet.hpp"

namespace armlab::hil {

using dxl::Instruction;
using dxl::StatusError;

namespace {

constexpr double kTrackingTimeConstant = 4e-3;  // [s] horn following the profile
constexpr double kPwmTimeConstant = 20e-3;      // [s] speed settling under a PWM step
constexpr double kStiffness = 10.0;             // [1/rad] following error at which effort saturates

enum class ReplyClass : std::uint8_t { kPing, kRead, kOther };

bool level_allows(std::uint8_t level, ReplyClass c) {
  switch (c) {
    case ReplyClass::kPing:
      return true;
    case ReplyClass::kRead:
      return level >= 1;
    case ReplyClass::kOther:
      return level >= 2;
  }
  return false;
}

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

// Collects the status packets one instruction causes, in wire order.
struct ServoBus::Pending {
  ServoBus& bus;
  std::vector<Transmission>& out;
  double cursor;  // [s] earliest time the next reply may start

  void send(std::span<const std::uint8_t> bytes, double delay) {
    if (bytes.empty()) return;
    if (bus.faults_.drop_status_fraction > 0 &&
        std::uniform_real_distribution<double>(0, 1)(bus.rng_) < bus.faults_.drop_status_fraction) {
      ++bus.counters_.dropped_status;
      return;
    }
    double extra = bus.faults_.extra_delay;
    if (bus.faults_.delay_jitter > 0) {
      extra += std::uniform_real_distribution<double>(0, bus.faults_.delay_jitter)(bus.rng_);
    }
    Transmission t;
    // Without pacing replies go out at once: neither wire time nor return delay is modelled.
    t.start = std::max(cursor, bus.line_free_) + (bus.options_.pace ? delay : 0.0) + extra;
    t.bytes.assign(bytes.begin(), bytes.end());
    if (bus.faults_.corrupt_byte_fraction > 0) {
      std::uniform_real_distribution<double> u(0, 1);
      std::uniform_int_distribution<int> bit(0, 7);
      for (std::uint8_t& b : t.bytes) {
        if (u(bus.rng_) < bus.faults_.corrupt_byte_fraction) {
          b = static_cast<std::uint8_t>(b ^ (1U << bit(bus.rng_)));
          ++bus.counters_.corrupted_bytes;
        }
      }
    }
    const double end = t.start + bus.wire_time(t.bytes.size());
    cursor = end;
    bus.line_free_ = end;
    ++bus.counters_.status_packets;
    out.push_back(std::move(t));
  }

  // A status packet from servo `index` (with the ID it had when the instruction came).
  void status(std::size_t index, std::uint8_t id, ReplyClass c, StatusError error,
              std::span<const std::uint8_t> params) {
    const EmulatedServo& s = bus.servos_[index];
    if (!level_allows(s.status_return_level(), c)) return;
    dxl::PacketBuffer buf;
    const std::size_t n = dxl::encode_status(id, s.status_byte(error), params, buf.storage());
    send(std::span<const std::uint8_t>(buf.data(), n), s.return_delay());
  }
};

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

void ServoBus::handle_rejected(const dxl::RejectedPacket& rejected, double arrival,
                               std::vector<Transmission>& out) {
  spdlog::debug("bus: packet for ID {} (instruction 0x{:02X}) rejected: {}", rejected.id,
                rejected.instruction,
                rejected.reason == dxl::RejectedPacket::Reason::kCrc      ? "CRC mismatch"
                : rejected.reason == dxl::RejectedPacket::Reason::kLength ? "bad length"
                                                                          : "bad byte stuffing");
  if (rejected.reason != dxl::RejectedPacket::Reason::kCrc || rejected.id == dxl::kBroadcastId)
    return;
  const int i = find_servo(rejected.id);
  if (i < 0 || !hears(static_cast<std::size_t>(i))) return;
  Pending p{*this, out, arrival};
  p.status(static_cast<std::size_t>(i), rejected.id, ReplyClass::kOther, StatusError::kCrc, {});
}

// The instruction being handled: whom it addresses (resolved when it arrived, before any
// of its writes can change an ID) and its parameters.
struct ServoBus::Request {
  std::uint8_t id;
  bool broadcast;
  std::span<const std::uint8_t> params;
  int primary_index;    // the servo with that ID, -1 if none (or broadcast)
  bool primary_hears;   // that servo exists and hears the bus
  std::size_t primary;  // primary_index, 0 when there is none
  double now;           // [s] when the instruction was complete
};

// One item of a broadcast read: whom to read, where and how much.
struct ServoBus::ReadItem {
  std::uint8_t id;
  std::uint16_t address;
  std::uint16_t length;
};

// A listed servo that answers a broadcast read, with what it read.
struct ServoBus::ReadAnswer {
  std::size_t index;
  ReadItem item;
  StatusError error;
  std::array<std::uint8_t, 256> data;
};

void ServoBus::handle(const dxl::Packet& packet, double arrival, std::vector<Transmission>& out) {
  if (packet.is_status()) return;  // another master's or an echoed status: not for servos
  ++counters_.instructions;
  Pending pending{*this, out, arrival};
  Request r{packet.id, packet.id == dxl::kBroadcastId, packet.params, -1, false, 0, arrival};
  r.primary_index = r.broadcast ? -1 : find_servo(r.id);
  r.primary_hears = r.primary_index >= 0 && hears(static_cast<std::size_t>(r.primary_index));
  r.primary = static_cast<std::size_t>(std::max(r.primary_index, 0));

  const auto instruction = static_cast<Instruction>(packet.instruction);
  switch (instruction) {
    case Instruction::kPing:
      return on_ping(r, pending);
    case Instruction::kRead:
      return on_read(r, pending);
    case Instruction::kWrite:
      return on_write(r, pending, false);
    case Instruction::kRegWrite:
      return on_write(r, pending, true);
    case Instruction::kAction:
      return on_action(r, pending);
    case Instruction::kFactoryReset:
      return on_factory_reset(r, pending);
    case Instruction::kReboot:
      return on_reboot(r, pending);
    case Instruction::kClear:
      return on_clear(r, pending);
    case Instruction::kControlTableBackup:
      return on_backup(r, pending);
    case Instruction::kSyncRead:
    case Instruction::kFastSyncRead:
    case Instruction::kBulkRead:
    case Instruction::kFastBulkRead:
      return on_broadcast_read(r, pending, instruction);
    case Instruction::kSyncWrite:
      return on_sync_write(r);
    case Instruction::kBulkWrite:
      return on_bulk_write(r);
    case Instruction::kStatus:
      return;
  }
  // An instruction the firmware does not know.
  if (r.primary_hears)
    pending.status(r.primary, r.id, ReplyClass::kOther, StatusError::kInstruction, {});
}

std::vector<std::size_t> ServoBus::write_targets(std::uint8_t target) const {
  std::vector<std::size_t> v;
  for (std::size_t i = 0; i < servos_.size(); ++i) {
    if (!hears(i)) continue;
    if (target == dxl::kBroadcastId || servos_[i].id() == target ||
        (servos_[i].secondary_id() == target && servos_[i].secondary_id() <= dxl::kMaxId)) {
      v.push_back(i);
    }
  }
  return v;
}

void ServoBus::on_ping(const Request& r, Pending& pending) {
  std::vector<std::size_t> order;
  if (r.broadcast) {
    for (std::size_t i = 0; i < servos_.size(); ++i) {
      if (hears(i)) order.push_back(i);
    }
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return servos_[a].id() < servos_[b].id(); });
  } else if (r.primary_hears) {
    order.push_back(r.primary);
  }
  for (const std::size_t i : order) {
    std::array<std::uint8_t, 3> info{};
    dxl::put_u16(info, 0, servos_[i].model().model_number);
    info[2] = static_cast<std::uint8_t>(servos_[i].value(dxl::reg::kFirmwareVersion));
    pending.status(i, servos_[i].id(), ReplyClass::kPing, StatusError::kNone, info);
  }
}

void ServoBus::on_read(const Request& r, Pending& pending) {
  if (!r.primary_hears) return;
  if (r.params.size() != 4) {
    pending.status(r.primary, r.id, ReplyClass::kRead, StatusError::kDataLength, {});
    return;
  }
  const std::uint16_t address = dxl::get_u16(r.params, 0);
  const std::uint16_t length = dxl::get_u16(r.params, 2);
  std::array<std::uint8_t, 256> data{};
  const StatusError e =
      length <= data.size() ? servos_[r.primary].read(address, length, data) : StatusError::kAccess;
  pending.status(r.primary, r.id, ReplyClass::kRead, e,
                 e == StatusError::kNone ? std::span<const std::uint8_t>(data.data(), length)
                                         : std::span<const std::uint8_t>{});
}

void ServoBus::on_write(const Request& r, Pending& pending, bool reg_write) {
  if (r.params.size() < 3) {
    if (r.primary_hears)
      pending.status(r.primary, r.id, ReplyClass::kOther, StatusError::kDataLength, {});
    return;
  }
  const std::uint16_t address = dxl::get_u16(r.params, 0);
  const auto data = r.params.subspan(2);
  for (const std::size_t i : write_targets(r.id)) {
    const std::uint8_t old_id = servos_[i].id();
    const bool secondary = !r.broadcast && servos_[i].id() != r.id;
    const StatusError e = reg_write ? servos_[i].register_write(address, data, secondary)
                                    : servos_[i].write(address, data, r.now, secondary);
    if (!r.broadcast && static_cast<int>(i) == r.primary_index) {
      pending.status(i, old_id, ReplyClass::kOther, e, {});
    }
  }
}

void ServoBus::on_action(const Request& r, Pending& pending) {
  for (const std::size_t i : write_targets(r.id)) {
    const StatusError e = servos_[i].action(r.now);
    if (!r.broadcast && static_cast<int>(i) == r.primary_index) {
      pending.status(i, r.id, ReplyClass::kOther, e, {});
    }
  }
}

void ServoBus::on_factory_reset(const Request& r, Pending& pending) {
  const auto& params = r.params;
  const bool valid_mode =
      params.size() == 1 && (params[0] == 0xFF || params[0] == 0x01 || params[0] == 0x02);
  if (r.broadcast) {
    // Reset All is never run on broadcast; the other options run on every servo, silently.
    if (!valid_mode || params[0] == 0xFF) return;
    for (std::size_t i = 0; i < servos_.size(); ++i) {
      if (hears(i))
        (void)servos_[i].factory_reset(static_cast<dxl::FactoryResetMode>(params[0]), r.now);
    }
    return;
  }
  if (!r.primary_hears) return;
  if (!valid_mode) {
    pending.status(r.primary, r.id, ReplyClass::kOther, StatusError::kDataRange, {});
    return;
  }
  if (servos_[r.primary].torque_enabled()) {
    pending.status(r.primary, r.id, ReplyClass::kOther, StatusError::kAccess, {});
    return;
  }
  pending.status(r.primary, r.id, ReplyClass::kOther, StatusError::kNone, {});
  (void)servos_[r.primary].factory_reset(static_cast<dxl::FactoryResetMode>(params[0]), r.now);
}

void ServoBus::on_reboot(const Request& r, Pending& pending) {
  if (r.broadcast) {
    for (std::size_t i = 0; i < servos_.size(); ++i) {
      if (hears(i)) servos_[i].reboot(r.now);
    }
    return;
  }
  if (!r.primary_hears) return;
  pending.status(r.primary, r.id, ReplyClass::kOther, StatusError::kNone, {});
  servos_[r.primary].reboot(r.now);
}

void ServoBus::on_clear(const Request& r, Pending& pending) {
  if (r.broadcast || !r.primary_hears) return;
  static constexpr std::array<std::uint8_t, 5> kKey{0x01, 0x44, 0x58, 0x4C, 0x22};
  const bool ok =
      r.params.size() == kKey.size() && std::equal(kKey.begin(), kKey.end(), r.params.begin());
  const StatusError e = ok ? servos_[r.primary].clear_multi_turn() : StatusError::kDataRange;
  pending.status(r.primary, r.id, ReplyClass::kOther, e, {});
}

void ServoBus::on_backup(const Request& r, Pending& pending) {
  if (r.broadcast || !r.primary_hears) return;
  const auto& params = r.params;
  const bool ok = params.size() == 5 && (params[0] == 0x01 || params[0] == 0x02) &&
                  params[1] == 0x43 && params[2] == 0x54 && params[3] == 0x52 && params[4] == 0x4C;
  const StatusError e =
      ok ? servos_[r.primary].backup(params[0] == 0x01, r.now) : StatusError::kDataRange;
  pending.status(r.primary, r.id, ReplyClass::kOther, e, {});
}

// Sync Read, Fast Sync Read, Bulk Read and Fast Bulk Read: answered only on broadcast.
void ServoBus::on_broadcast_read(const Request& r, Pending& pending, Instruction inst) {
  if (!r.broadcast) return;
  const bool fast = inst == Instruction::kFastSyncRead || inst == Instruction::kFastBulkRead;
  const bool bulk = inst == Instruction::kBulkRead || inst == Instruction::kFastBulkRead;
  std::vector<ReadItem> items;
  if (!parse_read_items(r.params, bulk, items)) return;
  const std::vector<ReadAnswer> answers = read_answers(items);
  if (answers.empty()) return;
  if (fast) return send_fast_reply(items, answers, pending);
  for (const ReadAnswer& a : answers) {
    pending.status(a.index, a.item.id, ReplyClass::kRead, a.error,
                   a.error == StatusError::kNone
                       ? std::span<const std::uint8_t>(a.data.data(), a.item.length)
                       : std::span<const std::uint8_t>{});
  }
}

bool ServoBus::parse_read_items(std::span<const std::uint8_t> params, bool bulk,
                                std::vector<ReadItem>& items) {
  if (bulk) {
    // id, address, length for each servo.
    if (params.empty() || params.size() % 5 != 0) return false;
    for (std::size_t at = 0; at < params.size(); at += 5) {
      items.push_back({params[at], dxl::get_u16(params, at + 1), dxl::get_u16(params, at + 3)});
    }
    return true;
  }
  // One address and length, then the IDs.
  if (params.size() < 5) return false;
  const std::uint16_t address = dxl::get_u16(params, 0);
  const std::uint16_t length = dxl::get_u16(params, 2);
  for (std::size_t at = 4; at < params.size(); ++at) items.push_back({params[at], address, length});
  return true;
}

// The servos that will answer, in the order the instruction lists them.
std::vector<ServoBus::ReadAnswer> ServoBus::read_answers(const std::vector<ReadItem>& items) {
  std::vector<ReadAnswer> answers;
  for (const ReadItem& item : items) {
    const int i = find_servo(item.id);
    if (i < 0 || !hears(static_cast<std::size_t>(i))) continue;
    ReadAnswer a{static_cast<std::size_t>(i), item, StatusError::kNone, {}};
    a.error = item.length <= a.data.size()
                  ? servos_[a.index].read(item.address, item.length, a.data)
                  : StatusError::kAccess;
    if (a.error != StatusError::kNone) a.data.fill(0);
    if (!level_allows(servos_[a.index].status_return_level(), ReplyClass::kRead)) continue;
    answers.push_back(a);
  }
  return answers;
}

// Fast reply: the slots of every listed servo make one packet; a servo that does not answer
// leaves its bytes out, so the packet arrives broken, as on a real bus.
void ServoBus::send_fast_reply(const std::vector<ReadItem>& items,
                               const std::vector<ReadAnswer>& answers, Pending& pending) {
  const auto answer_of = [&](const ReadItem& item) {
    return std::find_if(answers.begin(), answers.end(),
                        [&](const ReadAnswer& a) { return a.item.id == item.id; });
  };
  std::vector<dxl::FastSlot> slots;
  for (const ReadItem& item : items) {
    const auto it = answer_of(item);
    static constexpr std::array<std::uint8_t, 256> kZeros{};
    if (it == answers.end()) {
      slots.push_back({item.id, 0, std::span<const std::uint8_t>(kZeros.data(), item.length)});
    } else {
      slots.push_back({item.id, servos_[it->index].status_byte(it->error),
                       std::span<const std::uint8_t>(it->data.data(), item.length)});
    }
  }
  dxl::PacketBuffer buf;
  std::vector<std::size_t> ends(slots.size());
  const std::size_t n = dxl::encode_fast_status(slots, buf.storage(), ends);
  if (n == 0) return;
  std::size_t begin = 0;
  bool first = true;
  for (std::size_t k = 0; k < items.size(); ++k) {
    const auto it = answer_of(items[k]);
    if (it != answers.end()) {
      // The first servo waits its return delay; the others follow on at once.
      pending.send(std::span<const std::uint8_t>(buf.data() + begin, ends[k] - begin),
                   first ? servos_[it->index].return_delay() : 0.0);
      if (!first) --counters_.status_packets;  // one packet in all
      first = false;
    }
    begin = ends[k];
  }
}

void ServoBus::on_sync_write(const Request& r) {
  const auto& params = r.params;
  if (!r.broadcast || params.size() < 4) return;
  const std::uint16_t address = dxl::get_u16(params, 0);
  const std::uint16_t length = dxl::get_u16(params, 2);
  if (length == 0 || (params.size() - 4) % (std::size_t{length} + 1) != 0) return;
  for (std::size_t at = 4; at < params.size(); at += std::size_t{length} + 1) {
    for (const std::size_t i : write_targets(params[at])) {
      (void)servos_[i].write(address, params.subspan(at + 1, length), r.now,
                             servos_[i].id() != params[at]);
    }
  }
}

void ServoBus::on_bulk_write(const Request& r) {
  const auto& params = r.params;
  if (!r.broadcast) return;
  std::size_t at = 0;
  while (at + 5 <= params.size()) {
    const std::uint8_t target = params[at];
    const std::uint16_t address = dxl::get_u16(params, at + 1);
    const std::uint16_t length = dxl::get_u16(params, at + 3);
    if (at + 5 + length > params.size()) return;
    for (const std::size_t i : write_targets(target)) {
      (void)servos_[i].write(address, params.subspan(at + 5, length), r.now,
                             servos_[i].id() != target);
    }
    at += 5 + std::size_t{length};
  }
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
