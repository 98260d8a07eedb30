// What the flood tests (station_flood_test.cpp, hil_port_flood_test.cpp) share: a process's
// memory as /proc reports it, and a raw loopback connection that sends only what the peer
// takes and reads what it answers, held open until destroyed.
#pragma once

#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <fstream>
#include <functional>
#include <string>
#include <string_view>

namespace armlab::test {

// A /proc/PID/status field in kB ("VmRSS", "VmHWM"); -1 when missing.
inline long status_kb(pid_t pid, const std::string& field) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(field + ":", 0) == 0) return std::stol(line.substr(field.size() + 1));
  return -1;
}

class FloodConnection {
 public:
  using Clock = std::chrono::steady_clock;

  explicit FloodConnection(std::uint16_t port) : fd_(::socket(AF_INET, SOCK_STREAM, 0)) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ok_ = ::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
  }
  ~FloodConnection() { ::close(fd_); }
  FloodConnection(const FloodConnection&) = delete;
  FloodConnection& operator=(const FloodConnection&) = delete;

  // Sends what the peer takes within `wait` (never raising SIGPIPE): the bytes taken.
  std::size_t send(std::string_view b, std::chrono::milliseconds wait) {
    std::size_t done = 0;
    const auto until = Clock::now() + wait;
    while (ok_ && done < b.size() && Clock::now() < until) {
      pollfd p{fd_, POLLOUT, 0};
      if (::poll(&p, 1, 20) != 1) continue;
      if ((p.revents & (POLLERR | POLLHUP)) != 0) break;
      const ssize_t n = ::send(fd_, b.data() + done, b.size() - done, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n < 0 && errno == EAGAIN) continue;
      if (n <= 0) break;
      done += static_cast<std::size_t>(n);
    }
    return done;
  }
  // Reads into received() what arrives within `wait`, until `enough` holds of it or the peer
  // closes: whether it holds.
  bool receive(std::chrono::milliseconds wait,
               const std::function<bool(const std::string&)>& enough) {
    const auto until = Clock::now() + wait;
    while (!enough(in_) && Clock::now() < until) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) != 1) continue;
      char buf[65536];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, MSG_DONTWAIT);
      if (n <= 0) break;
      in_.append(buf, static_cast<std::size_t>(n));
    }
    return enough(in_);
  }
  [[nodiscard]] const std::string& received() const noexcept { return in_; }
  // Nothing has arrived and the connection is open.
  [[nodiscard]] bool quiet() {
    char c;
    const ssize_t n = ::recv(fd_, &c, 1, MSG_DONTWAIT | MSG_PEEK);
    return n < 0 && errno == EAGAIN;
  }

 private:
  int fd_;
  bool ok_ = false;
  std::string in_;
};

}  // namespace armlab::test
