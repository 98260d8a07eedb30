#include "armlab/hil/serial_link.hpp"

#include <poll.h>
#include <spdlog/spdlog.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <string>

#include "armlab/io/sim_clock.hpp"

namespace armlab::hil {

namespace {
// Paced bytes are handed to the pty in small groups, each once its last byte would have
// crossed the wire: what a USB adapter's receive FIFO does, at a granularity the kernel's
// timers can keep.
constexpr std::size_t kPacedChunk = 8;
constexpr double kIdlePoll = 1e-3;  // [s] physics tick while nothing happens

void sleep_until(std::chrono::steady_clock::time_point epoch, double t) {
  const auto deadline = epoch + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                    std::chrono::duration<double>(t));
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline.time_since_epoch());
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns.count() / 1000000000);
  ts.tv_nsec = static_cast<long>(ns.count() % 1000000000);
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}
}  // namespace

SerialLink::SerialLink(ServoBus& bus, std::mutex& mutex, int fd,
                       std::chrono::steady_clock::time_point epoch)
    : bus_(bus),
      mutex_(mutex),
      fd_(fd),
      epoch_(epoch),
      byte_time_(bus.options().pace ? 10.0 / bus.options().baud_rate : 0.0) {}

double SerialLink::now() const noexcept {
  if (lockstep_ != nullptr) return lockstep_->now();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_).count();
}

double SerialLink::next_due() const noexcept {
  if (queue_.empty()) return now() + kIdlePoll;
  const Transmission& t = queue_.front();
  if (byte_time_ <= 0) return t.start;
  const std::size_t upto = std::min(t.bytes.size(), sent_of_front_ + kPacedChunk);
  return t.start + static_cast<double>(upto) * byte_time_;
}

void SerialLink::run(const std::atomic<bool>& stop) {
  spdlog::debug("serial link: serving the pty{}",
                byte_time_ > 0 ? fmt::format(", paced at {:.1f} us a byte", byte_time_ * 1e6)
                               : std::string());
  while (!stop.load(std::memory_order_relaxed)) {
    const double wait = std::max(0.0, next_due() - now());
    if (!queue_.empty() && wait < 200e-6) {
      // Too close to poll with a millisecond timeout: sleep to the byte's time, then send.
      sleep_until(epoch_, next_due());
    } else {
      // Wait for input, or until shortly before the next byte is due (no busy polling).
      pollfd p{fd_, POLLIN, 0};
      const double until = queue_.empty() ? std::min(wait, kIdlePoll) : wait - 100e-6;
      const auto ns = static_cast<long>(std::max(0.0, until) * 1e9);
      const timespec ts{static_cast<time_t>(ns / 1000000000), ns % 1000000000};
      const int r = ::ppoll(&p, 1, &ts, nullptr);
      if (r > 0 && (p.revents & POLLIN) != 0) read_available();
    }
    write_due();
    if (queue_.empty()) {
      const std::lock_guard lock(mutex_);
      bus_.advance(now());
      bus_.check_timeout(now());
    }
  }
  spdlog::debug("serial link: stopped; {} reply bytes dropped for want of a reader",
                bytes_dropped_);
}

void SerialLink::run_lockstep(const std::atomic<bool>& stop, io::SimClock& clock) {
  lockstep_ = &clock;
  spdlog::debug("serial link: serving the pty in lockstep on {}", clock.path().string());
  auto next_check = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  auto last_move = std::chrono::steady_clock::now();
  const auto step = [this](std::int64_t to_ns) {
    const std::lock_guard lock(mutex_);
    bus_.advance(static_cast<double>(to_ns) * 1e-9);
    bus_.check_timeout(static_cast<double>(to_ns) * 1e-9);
  };
  while (!stop.load(std::memory_order_relaxed)) {
    const std::uint32_t seen = clock.activity();
    read_available();
    write_due();
    if (bytes_read_ < clock.bus_bytes()) {
      // Written by the controller, still on their way through the pty.
      pollfd p{fd_, POLLIN, 0};
      const timespec ts{0, 1000000};
      (void)::ppoll(&p, 1, &ts, nullptr);
      continue;
    }
    if (clock.advance(bytes_read_, step).moved) {
      last_move = std::chrono::steady_clock::now();
      continue;
    }
    // Someone is busy, or a message is on its way: wait until that changes.
    clock.wait_activity(seen, std::chrono::milliseconds(20));
    const auto wall = std::chrono::steady_clock::now();
    if (wall >= next_check) {
      next_check = wall + std::chrono::seconds(1);
      const std::string fixed = clock.recover(std::chrono::seconds(3));
      if (!fixed.empty()) spdlog::warn("lockstep: {} ({})", fixed, clock.describe());
      if (wall - last_move > std::chrono::seconds(5)) {
        spdlog::info("lockstep: the clock has not moved for {:.0f} s: {}",
                     std::chrono::duration<double>(wall - last_move).count(), clock.describe());
        last_move = wall;
      }
    }
  }
  lockstep_ = nullptr;
  spdlog::debug("serial link: stopped at {:.3f} s simulated; {} reply bytes dropped", clock.now(),
                bytes_dropped_);
}

void SerialLink::read_available() {
  std::array<std::uint8_t, 4096> buf{};
  for (;;) {
    const ssize_t n = ::read(fd_, buf.data(), buf.size());
    if (n <= 0) return;  // EAGAIN, or EIO while no client holds the port
    bytes_read_ += static_cast<std::uint64_t>(n);
    std::vector<Transmission> out;
    {
      const std::lock_guard lock(mutex_);
      bus_.receive(std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(n)), now(),
                   out);
    }
    for (Transmission& t : out) queue_.push_back(std::move(t));
  }
}

void SerialLink::write_bytes(const std::uint8_t* data, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd_, data, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      // Nobody is reading the port and its buffer is full: the bytes are lost, as on a
      // bus with no master listening.
      if (!dropping_) {
        spdlog::debug("serial link: pty not read ({}); dropping replies", std::strerror(errno));
      }
      dropping_ = true;
      bytes_dropped_ += n;
      return;
    }
    dropping_ = false;
    data += w;
    n -= static_cast<std::size_t>(w);
  }
}

void SerialLink::write_due() {
  const double t_now = now();
  while (!queue_.empty()) {
    Transmission& t = queue_.front();
    if (lockstep_ != nullptr) {  // simulated time: the wire took its time already
      write_bytes(t.bytes.data() + sent_of_front_, t.bytes.size() - sent_of_front_);
      queue_.pop_front();
      sent_of_front_ = 0;
      continue;
    }
    if (byte_time_ <= 0) {
      if (t.start > t_now) return;
      write_bytes(t.bytes.data(), t.bytes.size());
      queue_.pop_front();
      continue;
    }
    // Paced: send every byte that has finished crossing the wire by now.
    const double elapsed = t_now - t.start;
    if (elapsed <= 0) return;
    const auto crossed =
        std::min(t.bytes.size(), static_cast<std::size_t>(elapsed / byte_time_ + 1e-9));
    if (crossed > sent_of_front_ &&
        (crossed - sent_of_front_ >= kPacedChunk || crossed == t.bytes.size())) {
      write_bytes(t.bytes.data() + sent_of_front_, crossed - sent_of_front_);
      sent_of_front_ = crossed;
    }
    if (sent_of_front_ < t.bytes.size()) return;
    queue_.pop_front();
    sent_of_front_ = 0;
  }
}

}  // namespace armlab::hil
