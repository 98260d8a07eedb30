// Starts armlab-hil on a pty in a temporary directory and connects to it both ways: the
// servo bus through a SerialPort, the control interface through a HilClient.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/controller/packet_port.hpp"
#include "armlab/controller/serial_port.hpp"
#include "armlab/host/clients/hil_client.hpp"
#include "support/process.hpp"

namespace armlab::test {

struct HilProcess {
  TempDir dir;
  std::unique_ptr<ChildProcess> process;
  std::string pty;
  std::string link;
  std::uint16_t control_port = 0;

  explicit HilProcess(std::vector<std::string> extra_args = {}) {
    link = dir.path() + "/ttyDXL";
    std::vector<std::string> args{"--config", std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml",
                                  "--link", link};
    args.insert(args.end(), extra_args.begin(), extra_args.end());
    process = std::make_unique<ChildProcess>(ARMLAB_HIL_EXE, args);
    const auto p = process->wait_for_line("armlab-hil: pty ", std::chrono::seconds(10));
    const auto c = process->wait_for_line("armlab-hil: control ", std::chrono::seconds(10));
    if (!p || !c)
      throw std::runtime_error("armlab-hil did not start; output:\n" + process->output());
    pty = *p;
    control_port = static_cast<std::uint16_t>(std::stoi(c->substr(c->rfind(':') + 1)));
  }
  // The emulator stops cleanly on SIGTERM. Under the sanitizers a leak at exit
  // (LeakSanitizer's exit status 23) or a late error fails the test here.
  ~HilProcess() { expect_clean_exit(*process, "armlab-hil"); }
  HilProcess(const HilProcess&) = delete;
  HilProcess& operator=(const HilProcess&) = delete;

  static void expect_clean_exit(ChildProcess& p, const char* name) {
    const int status = p.stop();
    EXPECT_EQ(status, 0) << name << " exited with " << status
                         << " (23: LeakSanitizer found leaks; see its report on stderr); output:\n"
                         << p.output();
  }
};

class HilTest : public ::testing::Test {
 protected:
  void start(std::vector<std::string> extra_args = {}) {
    hil_ = std::make_unique<HilProcess>(std::move(extra_args));
    serial_ = std::make_unique<controller::SerialPort>(hil_->link, 1000000);
    bus_ = std::make_unique<controller::PacketPort>(*serial_);
    control_ = std::make_unique<host::HilClient>("127.0.0.1", hil_->control_port);
    config_ = load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  }
  void SetUp() override { start(); }

  // One instruction, one status from `id` (timeout 50 ms unless given).
  controller::RxResult transact(
      std::size_t n, std::uint8_t id, controller::StatusPacket& s,
      std::chrono::microseconds timeout = std::chrono::microseconds(50000)) {
    return bus_->transact(std::span<const std::uint8_t>(pkt_.data(), n), id, s, timeout);
  }
  // Writes `size` bytes of `value` at `address` and returns the status error byte (or -1 on
  // timeout).
  int write(std::uint8_t id, std::uint16_t address, std::int64_t value, std::size_t size) {
    std::array<std::uint8_t, 4> data{};
    dxl::put_value(data, value, size);
    const std::size_t n = dxl::encode_write(
        id, address, std::span<const std::uint8_t>(data.data(), size), pkt_.storage());
    controller::StatusPacket s;
    if (transact(n, id, s) != controller::RxResult::kOk) return -1;
    return s.error;
  }
  // Reads a register value, or nullopt on timeout / error status.
  std::optional<std::int64_t> read(
      std::uint8_t id, std::uint16_t address, std::size_t size, std::uint8_t* error_out = nullptr,
      std::chrono::microseconds timeout = std::chrono::microseconds(50000)) {
    const std::size_t n =
        dxl::encode_read(id, address, static_cast<std::uint16_t>(size), pkt_.storage());
    controller::StatusPacket s;
    if (transact(n, id, s, timeout) != controller::RxResult::kOk) return std::nullopt;
    if (error_out != nullptr) *error_out = s.error;
    if (s.params().size() != size) return std::nullopt;
    return dxl::get_value(s.params(), size, size > 1);  // 1-byte registers are unsigned
  }

  std::unique_ptr<HilProcess> hil_;
  std::unique_ptr<controller::SerialPort> serial_;
  std::unique_ptr<controller::PacketPort> bus_;
  std::unique_ptr<host::HilClient> control_;
  ArmConfig config_;
  dxl::PacketBuffer pkt_;
};

}  // namespace armlab::test
