// Runs a ServoBus on a file descriptor (the pty master): reads instructions as they come,
// writes each status packet at its time, paced byte by byte at the bus rate when asked.
// In lockstep (run_lockstep) the bus lives in simulated time: replies go out at once, and
// the link moves the shared clock whenever the system is quiet (io/sim_clock.hpp).
#pragma once

#include <atomic>
#include <chrono>
#include <deque>
#include <mutex>

#include "armlab/hil/bus.hpp"

namespace armlab::io {
class SimClock;
}  // namespace armlab::io

namespace armlab::hil {

class SerialLink {
 public:
  // `bus` is shared with the control interface; every access takes `mutex`.
  SerialLink(ServoBus& bus, std::mutex& mutex, int fd, std::chrono::steady_clock::time_point epoch);

  // Serves until `stop` becomes true. Returns after at most about a millisecond.
  void run(const std::atomic<bool>& stop);
  // Serves in simulated time until `stop`: answers at once, and whenever the system is
  // quiet moves `clock` to the earliest time a participant waits for, the physics first.
  void run_lockstep(const std::atomic<bool>& stop, io::SimClock& clock);

  [[nodiscard]] double now() const noexcept;  // [s] emulator time (simulated in lockstep)
  [[nodiscard]] std::uint64_t bytes_dropped() const noexcept { return bytes_dropped_; }

 private:
  void read_available();
  void write_due();
  [[nodiscard]] double next_due() const noexcept;
  void write_bytes(const std::uint8_t* data, std::size_t n);

  ServoBus& bus_;
  std::mutex& mutex_;
  int fd_;
  std::chrono::steady_clock::time_point epoch_;
  double byte_time_;  // [s] per byte when paced, else 0
  std::deque<Transmission> queue_;
  std::size_t sent_of_front_ = 0;  // bytes of queue_.front() already written
  std::uint64_t bytes_dropped_ = 0;
  std::uint64_t bytes_read_ = 0;      // from the master, since the start
  io::SimClock* lockstep_ = nullptr;  // set while run_lockstep() serves
  bool dropping_ = false;  // the last write found nobody reading (logged once per run of drops)
};

}  // namespace armlab::hil
