// A BusPort wired straight to the emulator (hil::ServoBus) in-process, on a simulated
// clock the test advances: controller code runs cycle by cycle against real servo
// firmware behaviour without a pty or threads.
#pragma once

#include <algorithm>
#include <deque>
#include <vector>

#include "armlab/controller/serial_port.hpp"
#include "armlab/hil/bus.hpp"

namespace armlab::test {

class EmulatedPort final : public controller::BusPort {
 public:
  explicit EmulatedPort(hil::ServoBus& bus) : bus_(bus) {}

  void set_time(double t) noexcept { now_ = t; }
  [[nodiscard]] double time() const noexcept { return now_; }

  // Hooks around the emulator's own work (e.g. to pause an allocation counter).
  void (*enter)() = nullptr;
  void (*leave)() = nullptr;

  bool write(std::span<const std::uint8_t> bytes, Clock::time_point) noexcept override {
    if (enter != nullptr) enter();
    out_.clear();
    bus_.receive(bytes, now_, out_);
    for (const hil::Transmission& t : out_) rx_.insert(rx_.end(), t.bytes.begin(), t.bytes.end());
    if (leave != nullptr) leave();
    return true;
  }
  long read(std::span<std::uint8_t> out, std::chrono::microseconds) noexcept override {
    // Everything the servos said is there at once; no reply means a timeout.
    if (enter != nullptr) enter();
    const std::size_t n = std::min(out.size(), rx_.size());
    std::copy_n(rx_.begin(), n, out.begin());
    rx_.erase(rx_.begin(), rx_.begin() + static_cast<std::ptrdiff_t>(n));
    if (leave != nullptr) leave();
    return static_cast<long>(n);
  }
  void flush_input() noexcept override {
    if (enter != nullptr) enter();
    rx_.clear();
    if (leave != nullptr) leave();
  }

 private:
  hil::ServoBus& bus_;
  double now_ = 0;
  std::vector<hil::Transmission> out_;
  std::deque<std::uint8_t> rx_;
};

}  // namespace armlab::test
