// The gate (gate.hpp): one thread polls the connections waiting for their request.
#include "gate.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <nlohmann/json.hpp>
#include <string_view>

#include "armlab/common/error.hpp"

namespace armlab::host::station {

namespace {

using Clock = std::chrono::steady_clock;

bool iequal(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

const char* reason(int status) {
  switch (status) {
    case 400:
      return "Bad Request";
    case 408:
      return "Request Timeout";
    case 411:
      return "Length Required";
    case 413:
      return "Payload Too Large";
    case 431:
      return "Request Header Fields Too Large";
    default:
      return "Error";
  }
}

// What the gate needs of a request's head: its lane and its body's length.
struct Head {
  Lane lane = Lane::kPage;
  std::size_t length = 0;  // [bytes] Content-Length
  int status = 0;          // non-zero: refuse with this
  std::string why;
  bool expect = false;  // Expect: 100-continue (curl's, before a body it has not sent)
};

Lane lane_of(std::string_view method, std::string_view target) {
  target = target.substr(0, target.find('?'));
  if (method == "POST") {
    return target == "/api/command/emergency-stop" ? Lane::kStop : Lane::kCommand;
  }
  return method == "GET" && target == "/api/events" ? Lane::kEvents : Lane::kPage;
}

// The head `h` (request line and headers, without the blank line) as the gate reads it.
Head parse_head(std::string_view h, std::size_t max_body) {
  Head out;
  const std::size_t eol = std::min(h.find("\r\n"), h.size());
  const std::string_view line = h.substr(0, eol);
  const std::size_t sp = line.find(' ');
  const std::size_t sp2 = sp == std::string_view::npos ? sp : line.find(' ', sp + 1);
  if (sp2 == std::string_view::npos) return {Lane::kPage, 0, 400, "not an HTTP request line"};
  out.lane = lane_of(line.substr(0, sp), line.substr(sp + 1, sp2 - sp - 1));
  bool have_length = false;
  for (std::size_t at = eol + 2; at < h.size();) {
    const std::size_t end = std::min(h.find("\r\n", at), h.size());
    const std::string_view field = h.substr(at, end - at);
    at = end + 2;
    const std::size_t colon = field.find(':');
    if (colon == std::string_view::npos) continue;  // httplib refuses it
    const std::string_view name = field.substr(0, colon);
    const std::string_view value = trim(field.substr(colon + 1));
    if (iequal(name, "Transfer-Encoding"))
      return {out.lane, 0, 411, "send the body with a Content-Length (no Transfer-Encoding)"};
    if (iequal(name, "Expect")) out.expect = iequal(value, "100-continue");
    if (!iequal(name, "Content-Length")) continue;
    std::uint64_t n = 0;
    const bool digits =
        !value.empty() && value.size() <= 19 && std::all_of(value.begin(), value.end(), [](char c) {
          return std::isdigit(static_cast<unsigned char>(c)) != 0;
        });
    if (!digits || have_length)
      return {out.lane, 0, 400, "Content-Length: give one length in bytes"};
    for (const char c : value) n = n * 10 + static_cast<std::uint64_t>(c - '0');
    if (n > max_body)
      return {out.lane, 0, 413,
              "the body is " + std::to_string(n) + " bytes; the station takes at most " +
                  std::to_string(max_body) + " bytes"};
    out.length = static_cast<std::size_t>(n);
    have_length = true;
  }
  return out;
}

void close_fd(int fd) {
  ::shutdown(fd, SHUT_RDWR);
  ::close(fd);
}

}  // namespace

struct Gate::Conn {
  int fd = -1;
  std::string in;
  Clock::time_point since;     // when it came to the gate
  Clock::time_point deadline;  // for the headers, then the body, then the linger
  std::size_t head_end = 0;    // 0: the headers have not all arrived
  std::size_t need = 0;        // [bytes] the whole request, once the headers are in
  Lane lane = Lane::kPage;
  bool lingering = false;  // answered by the gate: dropping what still comes
  std::size_t dropped = 0;
  bool done = false;  // handed on or closed
};

Gate::Gate(const HttpLimits& limits, Dispatch dispatch)
    : limits_(limits), dispatch_(std::move(dispatch)) {
  wake_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake_ < 0) throw IoError(errno_message("station: eventfd", errno));
  thread_ = std::thread([this] { loop(); });
}

Gate::~Gate() {
  stop();
  ::close(wake_);
}

void Gate::add(int fd, std::string rest) {
  {
    const std::lock_guard lock(mutex_);
    if (!stopped_) {
      incoming_.emplace_back(fd, std::move(rest));
      const std::uint64_t one = 1;
      (void)!::write(wake_, &one, sizeof one);
      return;
    }
  }
  close_fd(fd);
}

void Gate::stop() {
  {
    const std::lock_guard lock(mutex_);
    if (stopped_) return;
    stopped_ = true;
    const std::uint64_t one = 1;
    (void)!::write(wake_, &one, sizeof one);
  }
  if (thread_.joinable()) thread_.join();
  for (auto& [fd, rest] : incoming_) close_fd(fd);
  incoming_.clear();
}

Gate::Counts Gate::counts() const {
  return {slow_.load(), large_.load(), evicted_.load(), waiting_.load()};
}

void Gate::take_incoming() {
  std::vector<std::pair<int, std::string>> in;
  {
    const std::lock_guard lock(mutex_);
    in.swap(incoming_);
  }
  const auto now = Clock::now();
  for (auto& [fd, rest] : in) {
    std::erase_if(conns_, [](const auto& c) { return c->done; });
    if (!conns_.empty() && conns_.size() >= limits_.max_waiting) {
      // The one that has waited longest makes room: a flood of slow connections cannot keep
      // a new one (an emergency stop) out.
      auto oldest =
          std::min_element(conns_.begin(), conns_.end(),
                           [](const auto& a, const auto& b) { return a->since < b->since; });
      close_fd((*oldest)->fd);
      conns_.erase(oldest);
      ++evicted_;
    }
    auto c = std::make_unique<Conn>();
    c->fd = fd;
    c->in = std::move(rest);
    c->since = now;
    c->deadline = now + limits_.header_deadline;
    conns_.push_back(std::move(c));
    progress(*conns_.back());  // a pipelined request may be whole already
  }
}

void Gate::loop() {
  std::vector<pollfd> fds;
  for (;;) {
    {
      const std::lock_guard lock(mutex_);
      if (stopped_) break;
    }
    take_incoming();
    std::erase_if(conns_, [](const auto& c) { return c->done; });
    waiting_ = conns_.size();
    auto next = Clock::now() + std::chrono::seconds(1);
    fds.assign(1, pollfd{wake_, POLLIN, 0});
    for (const auto& c : conns_) {
      fds.push_back(pollfd{c->fd, POLLIN, 0});
      next = std::min(next, c->deadline);
    }
    const auto wait = std::chrono::ceil<std::chrono::milliseconds>(next - Clock::now());
    (void)::poll(fds.data(), fds.size(), static_cast<int>(std::max<std::int64_t>(0, wait.count())));
    if ((fds[0].revents & POLLIN) != 0) {
      std::uint64_t n = 0;
      (void)!::read(wake_, &n, sizeof n);
    }
    for (std::size_t i = 0; i < conns_.size(); ++i) {
      if ((fds[i + 1].revents & (POLLIN | POLLHUP | POLLERR)) != 0) read_from(*conns_[i]);
    }
    const auto now = Clock::now();
    for (const auto& c : conns_) {
      if (!c->done && now >= c->deadline) expire(*c);
    }
  }
  for (const auto& c : conns_) {
    if (!c->done) close_fd(c->fd);
  }
  conns_.clear();
  waiting_ = 0;
}

void Gate::read_from(Conn& c) {
  std::array<char, 16384> buf;
  const ssize_t n = ::recv(c.fd, buf.data(), buf.size(), MSG_DONTWAIT);
  if (n < 0 && (errno == EAGAIN || errno == EINTR)) return;
  if (n <= 0) {  // the client has gone (or closed its half after a partial request)
    close_fd(c.fd);
    c.done = true;
    return;
  }
  if (c.lingering) {
    c.dropped += static_cast<std::size_t>(n);
    if (c.dropped > kLingerBytes) {
      close_fd(c.fd);
      c.done = true;
    }
    return;
  }
  c.in.append(buf.data(), static_cast<std::size_t>(n));
  progress(c);
}

void Gate::progress(Conn& c) {
  if (c.done || c.lingering) return;
  if (c.head_end == 0) {
    while (c.in.starts_with("\r\n")) c.in.erase(0, 2);  // blank lines before a request
    const std::size_t end = c.in.find("\r\n\r\n");
    if (end == std::string::npos || end + 4 > limits_.max_header) {
      if (c.in.size() > limits_.max_header)
        refuse(c, 431,
               "the request line and headers are over " + std::to_string(limits_.max_header) +
                   " bytes");
      return;
    }
    const Head h = parse_head(std::string_view(c.in).substr(0, end), limits_.max_body);
    if (h.status != 0) return refuse(c, h.status, h.why);
    c.head_end = end + 4;
    c.need = c.head_end + h.length;
    c.lane = h.lane;
    c.deadline = Clock::now() + limits_.body_deadline;
    if (h.expect && c.in.size() < c.need) {
      constexpr std::string_view kContinue = "HTTP/1.1 100 Continue\r\n\r\n";
      (void)::send(c.fd, kContinue.data(), kContinue.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
    }
  }
  if (c.in.size() < c.need) return;
  GateRequest r{c.fd, c.in.substr(0, c.need), c.in.substr(c.need), c.lane};
  c.done = true;
  dispatch_(std::move(r));
}

void Gate::expire(Conn& c) {
  if (c.lingering || (c.in.empty() && c.head_end == 0)) {  // idle, or its answer had its time
    close_fd(c.fd);
    c.done = true;
    return;
  }
  const bool head = c.head_end == 0;
  const auto ms = head ? limits_.header_deadline : limits_.body_deadline;
  ++slow_;
  refuse(c, 408,
         std::string(head ? "the request line and headers" : "the body") +
             " did not arrive within " + std::to_string(ms.count()) + " ms");
}

void Gate::refuse(Conn& c, int status, const std::string& why) {
  if (status != 408) ++large_;
  const std::string body = nlohmann::json{{"error", why}}.dump();
  const std::string out = "HTTP/1.1 " + std::to_string(status) + " " + reason(status) +
                          "\r\nContent-Type: application/json\r\nCache-Control: no-store\r\n"
                          "Connection: close\r\nContent-Length: " +
                          std::to_string(body.size()) + "\r\n\r\n" + body;
  // A few hundred bytes into an empty send buffer: a client that does not read loses them.
  (void)::send(c.fd, out.data(), out.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
  ::shutdown(c.fd, SHUT_WR);
  c.lingering = true;
  c.in.clear();
  c.in.shrink_to_fit();
  c.deadline = Clock::now() + kLinger;
}

}  // namespace armlab::host::station
