#include "armlab/controller/serial_port.hpp"

#include <fcntl.h>
#include <linux/serial.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>

#include "armlab/common/error.hpp"

namespace armlab::controller {

namespace {
speed_t standard_speed(std::uint32_t baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 1000000:
      return B1000000;
    case 2000000:
      return B2000000;
    case 3000000:
      return B3000000;
    case 4000000:
      return B4000000;
    default:
      return 0;
  }
}
}  // namespace

SerialPort::SerialPort(const std::string& path, std::uint32_t baud_rate)
    : path_(path), baud_rate_(baud_rate) {
  if (baud_rate == 0) throw IoError(path + ": baud rate 0 is not a rate");
  fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) throw IoError(errno_message("open serial port " + path, errno));
  termios tio{};
  if (::tcgetattr(fd_, &tio) != 0) {
    const int err = errno;
    ::close(fd_);
    throw IoError(errno_message(path + ": not a serial port (tcgetattr)", err));
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | CRTSCTS | PARENB);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  const speed_t speed = standard_speed(baud_rate);
  if (speed != 0) {
    ::cfsetispeed(&tio, speed);
    ::cfsetospeed(&tio, speed);
  }
  if (::tcsetattr(fd_, TCSANOW, &tio) != 0) {
    const int err = errno;
    ::close(fd_);
    throw IoError(errno_message(path + ": cannot set raw mode", err));
  }
  if (speed == 0) {
    const int err = detail::set_custom_baud(fd_, baud_rate);
    if (err != 0) {
      ::close(fd_);
      throw IoError(
          errno_message(path + ": cannot set custom baud rate " + std::to_string(baud_rate), err));
    }
  }
  // FTDI adapters batch received bytes for up to the latency timer (16 ms by default);
  // ASYNC_LOW_LATENCY asks the driver not to. A pty has no such setting.
  serial_struct ss{};
  if (::ioctl(fd_, TIOCGSERIAL, &ss) == 0) {
    ss.flags |= ASYNC_LOW_LATENCY;
    low_latency_ = ::ioctl(fd_, TIOCSSERIAL, &ss) == 0;
  }
  flush_input();
}

SerialPort::~SerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

bool SerialPort::write(std::span<const std::uint8_t> bytes, Clock::time_point deadline) noexcept {
  std::size_t done = 0;
  const bool ok = write_some(bytes, deadline, done);
  if (tally_ != nullptr && done > 0) tally_(tally_context_, done);
  return ok;
}

bool SerialPort::write_some(std::span<const std::uint8_t> bytes, Clock::time_point deadline,
                            std::size_t& done) noexcept {
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN) return false;
      // The output buffer is full: wait for room, but not past the deadline.
      const auto left = deadline - Clock::now();
      if (left <= Clock::duration::zero()) return false;
      const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(left).count();
      const timespec ts{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
      pollfd p{fd_, POLLOUT, 0};
      if (::ppoll(&p, 1, &ts, nullptr) < 0 && errno != EINTR) return false;
      continue;
    }
    done += static_cast<std::size_t>(n);
  }
  return true;
}

long SerialPort::read(std::span<std::uint8_t> out, std::chrono::microseconds timeout) noexcept {
  const ssize_t first = ::read(fd_, out.data(), out.size());
  if (first > 0) return first;
  if (first < 0 && errno != EAGAIN && errno != EINTR) return -1;
  if (timeout.count() <= 0) return 0;
  pollfd p{fd_, POLLIN, 0};
  // ppoll for sub-millisecond timeouts.
  timespec ts{static_cast<time_t>(timeout.count() / 1000000),
              static_cast<long>((timeout.count() % 1000000) * 1000)};
  const int r = ::ppoll(&p, 1, &ts, nullptr);
  if (r <= 0) return r < 0 && errno != EINTR ? -1 : 0;
  const ssize_t n = ::read(fd_, out.data(), out.size());
  if (n < 0) return errno == EAGAIN || errno == EINTR ? 0 : -1;
  return n;
}

void SerialPort::flush_input() noexcept {
  ::tcflush(fd_, TCIFLUSH);
}

}  // namespace armlab::controller
