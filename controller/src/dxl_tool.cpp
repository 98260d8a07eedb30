// armlab-dxl: talks Dynamixel Protocol 2.0 on a serial port, for checking a bus by hand.
#include <CLI/CLI.hpp>
#include <array>
#include <chrono>
#include <iomanip>
#include <iostream>
#include <span>

#include "armlab/common/error.hpp"
#include "armlab/controller/packet_port.hpp"
#include "armlab/dxl/control_table.hpp"
#include "armlab/dxl/protocol.hpp"

namespace {

using armlab::controller::PacketPort;
using armlab::controller::RxResult;
using armlab::controller::StatusPacket;
namespace dxl = armlab::dxl;

std::string model_name(std::uint16_t number) {
  const dxl::ModelInfo* m = dxl::find_model(number);
  return m != nullptr ? std::string(m->name) : "model " + std::to_string(number);
}

int report(RxResult r, const StatusPacket& s, int id) {
  if (r == RxResult::kTimeout) {
    std::cout << "id " << id << ": no answer (timeout)\n";
    return 2;
  }
  if (r == RxResult::kIoError) {
    std::cout << "id " << id << ": serial port error\n";
    return 3;
  }
  if (s.error != 0) {
    std::cout << "id " << id << ": status " << dxl::describe_status_error(s.error) << "\n";
    return dxl::decode_status_error(s.error).ok() ? 0 : 4;
  }
  return 0;
}

// The bus the subcommands talk to, and the reply timeout.
struct Bus {
  PacketPort& port;
  std::chrono::microseconds timeout;

  // Sends the instruction in pkt[0, n) to `id` and waits for its status.
  RxResult transact(const dxl::PacketBuffer& pkt, std::size_t n, int id, StatusPacket& s) {
    return port.transact(std::span<const std::uint8_t>(pkt.data(), n),
                         static_cast<std::uint8_t>(id), s, timeout);
  }
};

int run_scan(Bus& bus) {
  dxl::PacketBuffer pkt;
  StatusPacket s;
  const std::size_t n = dxl::encode_ping(dxl::kBroadcastId, pkt.storage());
  if (!bus.port.send(std::span<const std::uint8_t>(pkt.data(), n))) return 3;
  int found = 0;
  while (bus.port.receive(s, PacketPort::Clock::now() + bus.timeout) == RxResult::kOk) {
    if (s.params().size() < 3) continue;
    std::cout << "id " << int{s.id} << ": " << model_name(dxl::get_u16(s.params(), 0))
              << ", firmware " << int{s.params()[2]} << "\n";
    ++found;
  }
  std::cout << found << " servo(s) answered\n";
  return found > 0 ? 0 : 2;
}

int run_ping(Bus& bus, int id) {
  dxl::PacketBuffer pkt;
  StatusPacket s;
  const std::size_t n = dxl::encode_ping(static_cast<std::uint8_t>(id), pkt.storage());
  const int rc = report(bus.transact(pkt, n, id, s), s, id);
  if (rc == 0 && s.params().size() >= 3) {
    std::cout << "id " << id << ": " << model_name(dxl::get_u16(s.params(), 0)) << ", firmware "
              << int{s.params()[2]} << "\n";
  }
  return rc;
}

int run_read(Bus& bus, int id, int addr, int len) {
  dxl::PacketBuffer pkt;
  StatusPacket s;
  const std::size_t n =
      dxl::encode_read(static_cast<std::uint8_t>(id), static_cast<std::uint16_t>(addr),
                       static_cast<std::uint16_t>(len), pkt.storage());
  const int rc = report(bus.transact(pkt, n, id, s), s, id);
  if (rc == 0 && s.params().size() == static_cast<std::size_t>(len)) {
    std::cout << dxl::get_value(s.params(), static_cast<std::size_t>(len), true) << "\n";
  }
  return rc;
}

int run_write(Bus& bus, int id, int addr, long long value, int size) {
  dxl::PacketBuffer pkt;
  StatusPacket s;
  std::array<std::uint8_t, 4> data{};
  dxl::put_value(data, value, static_cast<std::size_t>(size));
  const std::size_t n = dxl::encode_write(
      static_cast<std::uint8_t>(id), static_cast<std::uint16_t>(addr),
      std::span<const std::uint8_t>(data.data(), static_cast<std::size_t>(size)), pkt.storage());
  if (id == dxl::kBroadcastId)
    return bus.port.send(std::span<const std::uint8_t>(pkt.data(), n)) ? 0 : 3;
  return report(bus.transact(pkt, n, id, s), s, id);
}

int run_reboot(Bus& bus, int id) {
  dxl::PacketBuffer pkt;
  StatusPacket s;
  const std::size_t n = dxl::encode_reboot(static_cast<std::uint8_t>(id), pkt.storage());
  return report(bus.transact(pkt, n, id, s), s, id);
}

// The subcommands' arguments, filled by the parser.
struct Args {
  int ping_id = 1;
  int read_id = 1, read_addr = 0, read_len = 1;
  int write_id = 1, write_addr = 0, write_size = 1;
  long long write_value = 0;
  int reboot_id = 1;
};

struct Subcommands {
  CLI::App *scan, *ping, *read, *write, *reboot;
};

Subcommands add_subcommands(CLI::App& app, Args& a) {
  Subcommands c{};
  c.scan = app.add_subcommand("scan", "Broadcast Ping: list every servo that answers");
  c.ping = app.add_subcommand("ping", "Ping one servo");
  c.ping->add_option("id", a.ping_id, "Servo ID")->required()->check(CLI::Range(0, 252));
  c.read = app.add_subcommand("read", "Read LEN bytes at ADDR (prints the value little endian)");
  c.read->add_option("id", a.read_id)->required()->check(CLI::Range(0, 252));
  c.read->add_option("addr", a.read_addr)->required()->check(CLI::Range(0, 65535));
  c.read->add_option("len", a.read_len)->required()->check(CLI::Range(1, 4));
  c.write = app.add_subcommand("write", "Write VALUE (SIZE bytes, little endian) at ADDR");
  c.write->add_option("id", a.write_id)->required()->check(CLI::Range(0, 254));
  c.write->add_option("addr", a.write_addr)->required()->check(CLI::Range(0, 65535));
  c.write->add_option("value", a.write_value)->required();
  c.write->add_option("--size", a.write_size, "Bytes to write: 1, 2 or 4")
      ->check(CLI::IsMember({1, 2, 4}))
      ->capture_default_str();
  c.reboot = app.add_subcommand("reboot", "Reboot a servo (clears Hardware Error Status)");
  c.reboot->add_option("id", a.reboot_id)->required()->check(CLI::Range(0, 252));
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"armlab-dxl: Dynamixel Protocol 2.0 diagnostics on a serial port"};
  app.require_subcommand(1);
  std::string port_path = "/dev/ttyDXL";
  std::uint32_t baud = 1000000;
  int timeout_ms = 50;
  app.add_option("--port", port_path, "Serial port (U2D2 or the armlab-hil pty)")
      ->capture_default_str();
  app.add_option("--baud", baud, "Baud rate [bit/s]")->capture_default_str();
  app.add_option("--timeout", timeout_ms, "Reply timeout [ms]")
      ->capture_default_str()
      ->check(CLI::Range(1, 5000));
  Args a;
  const Subcommands c = add_subcommands(app, a);
  CLI11_PARSE(app, argc, argv);

  try {
    armlab::controller::SerialPort port(port_path, baud);
    PacketPort packets(port);
    Bus bus{packets, std::chrono::microseconds(timeout_ms * 1000)};
    if (*c.scan) return run_scan(bus);
    if (*c.ping) return run_ping(bus, a.ping_id);
    if (*c.read) return run_read(bus, a.read_id, a.read_addr, a.read_len);
    if (*c.write) return run_write(bus, a.write_id, a.write_addr, a.write_value, a.write_size);
    if (*c.reboot) return run_reboot(bus, a.reboot_id);
  } catch (const armlab::Error& e) {
    std::cerr << "armlab-dxl: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
