// hil_turnaround: how long the control loop's read of the arm takes against armlab-hil.
//
// Starts the emulator on a pty (in a temporary directory, reached through --link), opens
// the link with the controller's SerialPort at the emulator's baud rate, and times the round
// trip of a 7-servo Fast Sync Read of the 10 bytes at address 126 (IDs 1..7): from the
// instruction's write until the controller's PacketPort holds the complete reply. Three
// scenarios: unpaced at 1 Mbps (the emulator's own turnaround), paced at 1 Mbps and paced
// at 4 Mbps (wire time included, as on a real bus). Each is compared with its wire time,
// (instruction bytes + reply bytes) * 10 / baud.
//
// A plain main rather than Google Benchmark: it starts processes and wants percentiles.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/controller/packet_port.hpp"
#include "armlab/controller/serial_port.hpp"
#include "armlab/dxl/control_table.hpp"
#include "armlab/dxl/packet.hpp"
#include "armlab/dxl/parser.hpp"
#include "armlab/dxl/protocol.hpp"
#include "support/process.hpp"

namespace {

namespace dxl = armlab::dxl;
using armlab::controller::PacketPort;
using armlab::controller::RxResult;
using armlab::controller::SerialPort;
using armlab::controller::StatusPacket;
using Clock = std::chrono::steady_clock;

constexpr std::array<std::uint8_t, 7> kIds{1, 2, 3, 4, 5, 6, 7};
constexpr std::uint16_t kReadAddress = dxl::reg::kPresentCurrent;  // 126..135
constexpr std::uint16_t kReadLength = 10;
constexpr auto kReplyTimeout = std::chrono::milliseconds(50);

struct Options {
  std::size_t iterations = 2000;
  std::size_t warmup = 50;
  std::string hil = ARMLAB_HIL_EXE;
  std::string config = ARMLAB_SOURCE_DIR "/config/rx200.yaml";
};

struct Scenario {
  std::string_view name;
  bool pace;
  std::uint32_t baud;
};

struct Result {
  std::vector<double> round_trip_us;  // successful exchanges only
  std::size_t timeouts = 0;
  std::size_t bad_replies = 0;  // wrong size, wrong IDs, slot CRC or error byte
  std::size_t instruction_bytes = 0;
  std::size_t reply_bytes = 0;
  int exit_status = -1;
  bool stopped_line = false;
};

void usage(std::FILE* to) {
  std::fprintf(
      to,
      "usage: hil_turnaround [--iterations N] [--warmup N] [--hil PATH] [--config PATH]\n"
      "  Times a 7-servo Fast Sync Read round trip against armlab-hil: unpaced at 1 Mbps,\n"
      "  paced at 1 Mbps, paced at 4 Mbps. Defaults: 2000 iterations, 50 warm-up.\n");
}

std::size_t parse_count(const std::string& flag, const char* text, unsigned long long min) {
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text, &end, 10);
  if (end == text || *end != '\0' || text[0] == '-' || v < min || v > 10'000'000ULL) {
    throw std::invalid_argument(flag + ": expected a count from " + std::to_string(min) +
                                " to 10000000, got '" + text + "'");
  }
  return static_cast<std::size_t>(v);
}

Options parse_options(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      usage(stdout);
      std::exit(0);
    }
    if (i + 1 >= argc) throw std::invalid_argument(arg + ": unknown option or missing value");
    const char* value = argv[++i];
    if (arg == "--iterations") {
      o.iterations = parse_count(arg, value, 1);
    } else if (arg == "--warmup") {
      o.warmup = parse_count(arg, value, 0);
    } else if (arg == "--hil") {
      o.hil = value;
    } else if (arg == "--config") {
      o.config = value;
    } else {
      throw std::invalid_argument(arg + ": unknown option");
    }
  }
  if (::access(o.hil.c_str(), X_OK) != 0)
    throw std::invalid_argument("--hil " + o.hil + ": not an executable");
  if (::access(o.config.c_str(), R_OK) != 0)
    throw std::invalid_argument("--config " + o.config + ": not readable");
  return o;
}

// Size of the 7-slot reply the servos should send.
std::size_t expected_reply_size() {
  std::array<std::uint8_t, kReadLength> zeros{};
  std::array<dxl::FastSlot, kIds.size()> slots{};
  for (std::size_t i = 0; i < kIds.size(); ++i) slots[i] = dxl::FastSlot{kIds[i], 0, zeros};
  dxl::PacketBuffer out;
  return dxl::encode_fast_status(slots, out.storage());
}

std::size_t sync_write_goals_size() {
  std::array<std::uint8_t, 4 * kIds.size()> goals{};
  for (std::size_t i = 0; i < kIds.size(); ++i) dxl::put_u32(goals, 4 * i, 2048);
  dxl::PacketBuffer out;
  return dxl::encode_sync_write(dxl::reg::kGoalPosition, 4, kIds, goals, out.storage());
}

// A whole, clean reply: the right size, every ID in order, every slot's CRC and error byte good.
bool reply_ok(const StatusPacket& status, std::size_t expected_size) {
  if (status.raw.size() != expected_size) return false;
  std::array<std::uint16_t, kIds.size()> lengths{};
  lengths.fill(kReadLength);
  bool ok = true;
  const bool shaped = dxl::for_each_fast_slot(
      status.view(), lengths,
      [&](std::size_t index, std::uint8_t id, std::uint8_t error, std::span<const std::uint8_t>,
          bool crc_ok) { ok = ok && crc_ok && error == 0 && id == kIds[index]; });
  return shaped && ok;
}

Result run(const Scenario& scenario, const Options& options) {
  Result result;
  armlab::test::TempDir dir;
  const std::string link = dir.path() + "/ttyDXL";
  const std::string& config = options.config;  // --baud presets the servos' Baud Rate too
  std::vector<std::string> args{"--config", config,   "--link",
                                link,       "--baud", std::to_string(scenario.baud)};
  if (scenario.pace) args.emplace_back("--pace");

  armlab::test::ChildProcess hil(options.hil, args);
  const auto pty = hil.wait_for_line("armlab-hil: pty ", std::chrono::seconds(10));
  const auto control = hil.wait_for_line("armlab-hil: control ", std::chrono::seconds(10));
  if (!pty || !control)
    throw std::runtime_error("armlab-hil did not start; output:\n" + hil.output());

  dxl::PacketBuffer instruction;
  instruction.resize(
      dxl::encode_fast_sync_read(kReadAddress, kReadLength, kIds, instruction.storage()));
  result.instruction_bytes = instruction.size();
  result.reply_bytes = expected_reply_size();
  result.round_trip_us.reserve(options.iterations);
  {
    SerialPort serial(link, scenario.baud);
    PacketPort bus(serial);
    auto status = std::make_unique<StatusPacket>();
    for (std::size_t i = 0; i < options.warmup + options.iterations; ++i) {
      const auto t0 = Clock::now();
      const RxResult r =
          bus.transact(instruction.view(), dxl::kBroadcastId, *status, kReplyTimeout);
      const auto t1 = Clock::now();
      if (i < options.warmup) continue;
      if (r == RxResult::kIoError) throw std::runtime_error(link + ": serial port error");
      if (r == RxResult::kTimeout) {
        ++result.timeouts;
      } else if (!reply_ok(*status, result.reply_bytes)) {
        ++result.bad_replies;
      } else {
        result.round_trip_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      }
    }
  }
  result.exit_status = hil.stop();
  result.stopped_line =
      hil.wait_for_line("armlab-hil: stopped", std::chrono::milliseconds(500)).has_value();
  return result;
}

// The value below which a fraction `q` of the sorted samples fall (nearest rank).
double percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return NAN;
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size())));
  return sorted[std::clamp<std::size_t>(rank, 1, sorted.size()) - 1];
}

double wire_us(std::size_t bytes, std::uint32_t baud) {
  return static_cast<double>(bytes) * 10.0 / static_cast<double>(baud) * 1e6;
}

// The run's parameters and the table's header.
void print_header(const Options& options, std::size_t instruction, std::size_t reply) {
  std::printf(
      "hil_turnaround: Fast Sync Read of %u bytes at %u from IDs 1..7: instruction %zu B, reply "
      "%zu B\n",
      static_cast<unsigned>(kReadLength), static_cast<unsigned>(kReadAddress), instruction, reply);
  std::printf(
      "hil_turnaround: %zu timed round trips per scenario after %zu warm-up; emulator %s\n\n",
      options.iterations, options.warmup, options.hil.c_str());
  std::printf("%-17s %9s %9s %9s %9s %9s %9s %9s\n", "scenario", "p50 us", "p99 us", "max us",
              "min us", "wire us", "p50/wire", "failed");
}

struct Verdict {
  bool exchanges_good = true;  // every reply complete and valid, and some timed
  bool stops_clean = true;     // armlab-hil exited 0 and said it stopped
};

// Runs one scenario and prints its row (and what went wrong, if anything).
Verdict run_and_print(const Scenario& s, const Options& options) {
  Result r = run(s, options);
  std::sort(r.round_trip_us.begin(), r.round_trip_us.end());
  const double wire = wire_us(r.instruction_bytes + r.reply_bytes, s.baud);
  const double p50 = percentile(r.round_trip_us, 0.50);
  const std::size_t failed = r.timeouts + r.bad_replies;
  std::printf("%-17.*s %9.1f %9.1f %9.1f %9.1f %9.1f %9.2f %9zu\n", static_cast<int>(s.name.size()),
              s.name.data(), p50, percentile(r.round_trip_us, 0.99),
              r.round_trip_us.empty() ? NAN : r.round_trip_us.back(),
              r.round_trip_us.empty() ? NAN : r.round_trip_us.front(), wire, p50 / wire, failed);
  if (failed != 0) {
    std::printf("  %zu timeout(s) (%lld ms), %zu bad repl%s\n", r.timeouts,
                static_cast<long long>(kReplyTimeout.count()), r.bad_replies,
                r.bad_replies == 1 ? "y" : "ies");
  }
  if (r.exit_status != 0 || !r.stopped_line) {
    std::printf("  armlab-hil did not stop cleanly (exit status %d%s)\n", r.exit_status,
                r.stopped_line ? "" : ", no 'stopped' line");
  }
  return {failed == 0 && !r.round_trip_us.empty(), r.exit_status == 0 && r.stopped_line};
}

// What the wire allows: the loop rate a Fast Sync Read plus a Sync Write of the goals leaves.
void print_bus_limit(std::size_t instruction, std::size_t reply) {
  const std::size_t cycle = instruction + reply + sync_write_goals_size();
  std::printf(
      "\nwire time = (instruction + reply bytes) * 10 bit / baud; p50/wire = 1 means no "
      "overhead\n");
  std::printf(
      "bus-limited loop rate, Fast Sync Read (%zu B) + Sync Write of 7 goals (%zu B) = %zu B per "
      "cycle:\n",
      instruction + reply, sync_write_goals_size(), cycle);
  for (const std::uint32_t baud : {1000000U, 4000000U}) {
    const double us = wire_us(cycle, baud);
    std::printf("  %u Mbps: %.0f us per cycle, %.0f Hz\n", baud / 1000000U, us, 1e6 / us);
  }
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options options = parse_options(argc, argv);
    const std::array<Scenario, 3> scenarios{{
        {"unpaced, 1 Mbps", false, 1000000},
        {"paced, 1 Mbps", true, 1000000},
        {"paced, 4 Mbps", true, 4000000},
    }};
    const std::size_t reply = expected_reply_size();
    dxl::PacketBuffer probe;
    const std::size_t instruction =
        dxl::encode_fast_sync_read(kReadAddress, kReadLength, kIds, probe.storage());
    print_header(options, instruction, reply);
    Verdict all;
    for (const Scenario& s : scenarios) {
      const Verdict v = run_and_print(s, options);
      all.exchanges_good = all.exchanges_good && v.exchanges_good;
      all.stops_clean = all.stops_clean && v.stops_clean;
    }
    print_bus_limit(instruction, reply);
    std::printf(
        "every reply complete and valid: %s; armlab-hil stopped cleanly (SIGTERM, exit 0) every "
        "time: %s\n",
        all.exchanges_good ? "yes" : "NO", all.stops_clean ? "yes" : "NO");
    return all.exchanges_good && all.stops_clean ? 0 : 1;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "hil_turnaround: %s\n", e.what());
    usage(stderr);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil_turnaround: %s\n", e.what());
    return 1;
  }
}
