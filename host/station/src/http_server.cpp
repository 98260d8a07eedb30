// The station's HTTP server (http_server.hpp): the lanes and the stream a request is read
// from (the gate's bytes) and answered on (the socket).
#include "http_server.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>

namespace armlab::host::station {

namespace {

thread_local bool t_events_lane = false;

constexpr int kWriteTimeoutMs = 5000;  // a client that reads nothing this long is dropped

// One request's bytes, read already by the gate; the answer goes to the socket, each write
// waiting at most kWriteTimeoutMs for room.
class GateStream final : public httplib::Stream {
 public:
  GateStream(int fd, std::string bytes) : fd_(fd), in_(std::move(bytes)) {}

  bool is_readable() const override { return at_ < in_.size(); }
  bool is_writable() const override {
    pollfd p{fd_, POLLOUT, 0};
    return !failed_ && ::poll(&p, 1, kWriteTimeoutMs) == 1 && (p.revents & POLLOUT) != 0;
  }
  ssize_t read(char* ptr, size_t size) override {
    const std::size_t n = std::min(size, in_.size() - at_);
    std::copy_n(in_.data() + at_, n, ptr);
    at_ += n;
    return static_cast<ssize_t>(n);
  }
  ssize_t write(const char* ptr, size_t size) override {
    std::size_t sent = 0;
    while (sent < size && !failed_) {
      const ssize_t n = ::send(fd_, ptr + sent, size - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n > 0) {
        sent += static_cast<std::size_t>(n);
      } else if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
        if (!is_writable()) failed_ = true;
      } else {
        failed_ = true;
      }
    }
    return failed_ ? -1 : static_cast<ssize_t>(size);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    address(::getpeername, ip, port);
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    address(::getsockname, ip, port);
  }
  socket_t socket() const override { return fd_; }
  [[nodiscard]] bool failed() const noexcept { return failed_; }

 private:
  template <typename F>
  void address(F get, std::string& ip, int& port) const {
    sockaddr_storage a{};
    socklen_t len = sizeof a;
    ip.clear();
    port = 0;
    if (get(fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0) return;
    char text[INET6_ADDRSTRLEN] = {};
    if (a.ss_family == AF_INET) {
      const auto* v4 = reinterpret_cast<const sockaddr_in*>(&a);
      ::inet_ntop(AF_INET, &v4->sin_addr, text, sizeof text);
      port = ntohs(v4->sin_port);
    } else if (a.ss_family == AF_INET6) {
      const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&a);
      ::inet_ntop(AF_INET6, &v6->sin6_addr, text, sizeof text);
      port = ntohs(v6->sin6_port);
    }
    ip = text;
  }

  int fd_;
  std::string in_;
  std::size_t at_ = 0;
  bool failed_ = false;
};

// httplib's listening thread hands each connection straight to the gate.
class Inline final : public httplib::TaskQueue {
 public:
  void enqueue(std::function<void()> fn) override { fn(); }
  void shutdown() override {}
};

std::size_t threads_of(const HttpLimits& l, Lane lane) {
  switch (lane) {
    case Lane::kPage:
      return l.page_threads;
    case Lane::kCommand:
      return l.command_threads;
    case Lane::kStop:
      return l.stop_threads;
    case Lane::kEvents:
      return l.event_streams;
  }
  return 1;
}

}  // namespace

bool on_events_lane() noexcept {
  return t_events_lane;
}

StationServer::StationServer(const HttpLimits& limits)
    : limits_(limits), gate_(limits, [this](GateRequest r) { dispatch(std::move(r)); }) {
  new_task_queue = [] { return new Inline; };
  for (const Lane kind : {Lane::kPage, Lane::kCommand, Lane::kStop, Lane::kEvents}) {
    LaneThreads& lane = lanes_[static_cast<int>(kind)];
    for (std::size_t i = 0; i < std::max<std::size_t>(1, threads_of(limits_, kind)); ++i)
      lane.threads.emplace_back([this, &lane, kind] { work(lane, kind); });
  }
}

StationServer::~StationServer() {
  shut();
  for (LaneThreads& lane : lanes_) {
    {
      const std::lock_guard lock(lane.mutex);
      lane.cv.notify_all();
    }
    for (std::thread& t : lane.threads) t.join();
    for (GateRequest& r : lane.queue) ::close(r.fd);
  }
}

void StationServer::shut() {
  shut_ = true;
  stop();
  gate_.stop();
  for (LaneThreads& lane : lanes_) {
    const std::lock_guard lock(lane.mutex);
    lane.cv.notify_all();
  }
}

void StationServer::widen_backlog(int backlog) {
  if (::listen(svr_sock_, backlog) != 0)
    spdlog::warn("station: the listen backlog stays httplib's ({})", std::strerror(errno));
}

bool StationServer::process_and_close_socket(socket_t sock) {
  gate_.add(sock);
  return true;
}

void StationServer::dispatch(GateRequest r) {
  if (r.lane == Lane::kEvents) {
    // A thread of the events lane for it, or the page lane's refusal.
    if (events_busy_.fetch_add(1) >= std::max<std::size_t>(1, limits_.event_streams)) {
      --events_busy_;
      r.lane = Lane::kPage;
    }
  }
  LaneThreads& lane = lanes_[static_cast<int>(r.lane)];
  const std::lock_guard lock(lane.mutex);
  lane.queue.push_back(std::move(r));
  lane.cv.notify_one();
}

void StationServer::work(LaneThreads& lane, Lane kind) {
  t_events_lane = kind == Lane::kEvents;
  for (;;) {
    GateRequest r;
    {
      std::unique_lock lock(lane.mutex);
      lane.cv.wait(lock, [&] { return shut_ || !lane.queue.empty(); });
      if (lane.queue.empty()) return;  // shut
      r = std::move(lane.queue.front());
      lane.queue.pop_front();
    }
    serve(std::move(r));
    if (kind == Lane::kEvents) --events_busy_;
  }
}

void StationServer::serve(GateRequest r) {
  GateStream stream(r.fd, std::move(r.bytes));
  bool close = false;
  bool ok = false;
  try {
    ok = process_request(stream, shut_, close, nullptr);
  } catch (const std::exception& e) {  // httplib answers a handler's exception; a last guard
    spdlog::warn("station: a request ended with {}", e.what());
  }
  if (!ok || close || shut_ || stream.failed()) {
    ::shutdown(r.fd, SHUT_RDWR);
    ::close(r.fd);
    return;
  }
  gate_.add(r.fd, std::move(r.rest));
}

}  // namespace armlab::host::station
