// What each instruction does on the emulated bus, after the ROBOTIS e-manual (Protocol 2.0):
// which servos it reaches, what they do and which status packets they send back, in wire
// order. ServoBus::receive (bus.cpp) hands every complete or rejected packet here.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <random>

#include "armlab/dxl/packet.hpp"
#include "armlab/hil/bus.hpp"

namespace armlab::hil {

using dxl::Instruction;
using dxl::StatusError;

namespace {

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

}  // namespace armlab::hil
