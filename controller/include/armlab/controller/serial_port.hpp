// A serial port for the Dynamixel bus (U2D2 / FTDI adapter, or the emulator's pty).
//
// Raw 8N1, no flow control, any baud rate the driver takes (standard rates through termios,
// others through termios2 BOTHER), low-latency mode where the driver offers it. read() and
// write() never block longer than their timeout, so the control loop can call them.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace armlab::controller {

// The seam to the servo bus: a byte stream with bounded waits. SerialPort is the real one;
// tests plug the emulator in directly. Implementations must not allocate or throw.
class BusPort {
 public:
  virtual ~BusPort() = default;
  using Clock = std::chrono::steady_clock;
  // Writes all bytes, giving up at `deadline` (a full output buffer that does not drain);
  // false on an error or when the deadline passed.
  [[nodiscard]] virtual bool write(std::span<const std::uint8_t> bytes,
                                   Clock::time_point deadline) noexcept = 0;
  // Bytes available now, waiting at most `timeout` for the first: count, 0 on timeout, -1
  // on an error.
  [[nodiscard]] virtual long read(std::span<std::uint8_t> out,
                                  std::chrono::microseconds timeout) noexcept = 0;
  // Drops bytes received and not yet read.
  virtual void flush_input() noexcept = 0;
};

class SerialPort final : public BusPort {
 public:
  // Throws IoError naming the path and the OS error.
  SerialPort(const std::string& path, std::uint32_t baud_rate);
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  // Writes all bytes (the tty layer buffers them); false on an OS error or when the output
  // buffer did not take them by `deadline`.
  [[nodiscard]] bool write(std::span<const std::uint8_t> bytes,
                           Clock::time_point deadline) noexcept override;
  // Reads what is available, waiting at most `timeout` for the first byte. Returns the
  // byte count (0 on timeout), or -1 on an OS error.
  [[nodiscard]] long read(std::span<std::uint8_t> out,
                          std::chrono::microseconds timeout) noexcept override;
  // Discards bytes received but not read.
  void flush_input() noexcept override;

  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  [[nodiscard]] std::uint32_t baud_rate() const noexcept { return baud_rate_; }
  [[nodiscard]] bool low_latency() const noexcept { return low_latency_; }
  [[nodiscard]] int fd() const noexcept { return fd_; }
  // Told the size of every write once its bytes are in the port (in lockstep the emulator
  // waits for them before it moves the clock); nullptr for none. Not owned.
  using WriteTally = void (*)(void* context, std::size_t bytes) noexcept;
  void set_write_tally(WriteTally tally, void* context) noexcept {
    tally_ = tally;
    tally_context_ = context;
  }

 private:
  bool write_some(std::span<const std::uint8_t> bytes, Clock::time_point deadline,
                  std::size_t& done) noexcept;
  int fd_ = -1;
  WriteTally tally_ = nullptr;
  void* tally_context_ = nullptr;
  std::string path_;
  std::uint32_t baud_rate_;
  bool low_latency_ = false;
};

namespace detail {
// Sets an arbitrary input/output rate with termios2 (kept in its own translation unit:
// <asm/termbits.h> and <termios.h> cannot meet). Returns 0 or errno.
int set_custom_baud(int fd, std::uint32_t baud_rate) noexcept;
}  // namespace detail

}  // namespace armlab::controller
