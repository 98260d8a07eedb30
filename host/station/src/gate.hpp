// The station's door (no httplib here): every connection waits in the gate, on one thread
// that polls them all, until its whole request (the request line, the headers and the body
// its Content-Length announces) has arrived; only then is it handed on, with the lane its
// request line asks for, to take an HTTP thread. So no number of slow, silent or idle
// connections holds a thread the commands need.
//
// The gate answers by itself, and closes the connection, when a request is too slow (408:
// headers past HttpLimits::header_deadline, the body past body_deadline), too large (431
// headers, 413 a body over max_body, told by its Content-Length before any of it is read) or
// chunked (411). An idle connection closes silently at the header deadline. With
// max_waiting connections waiting, a new one closes the one that has waited longest.
// After its own answer the gate reads and drops what the client still sends, for a moment
// (at most kLingerBytes), so that the client reads the answer rather than a reset.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "armlab/host/station/station.hpp"

namespace armlab::host::station {

// Which threads serve a request.
enum class Lane : std::uint8_t {
  kPage,     // GET (the page, frames, queries) and anything else
  kCommand,  // POST /api/command/NAME
  kStop,     // POST /api/command/emergency-stop
  kEvents,   // GET /api/events
};

// A request read in full.
struct GateRequest {
  int fd = -1;
  std::string bytes;  // the request: line, headers and body
  std::string rest;   // what came after it (a pipelined next request)
  Lane lane = Lane::kPage;
};

class Gate {
 public:
  using Dispatch = std::function<void(GateRequest)>;
  static constexpr std::size_t kLingerBytes = 256U << 10;
  static constexpr std::chrono::milliseconds kLinger{1000};

  // `dispatch` is called on the gate's thread and must return at once.
  Gate(const HttpLimits& limits, Dispatch dispatch);
  ~Gate();
  Gate(const Gate&) = delete;
  Gate& operator=(const Gate&) = delete;

  // Takes `fd`: a connection just accepted, or one back after an answer with `rest` (bytes
  // already read past that request). Closes it at once when the gate has stopped.
  void add(int fd, std::string rest = {});
  // Closes every connection the gate holds and ends its thread; idempotent.
  void stop();

  struct Counts {
    std::uint64_t slow = 0;     // 408
    std::uint64_t large = 0;    // 413, 431
    std::uint64_t evicted = 0;  // closed for a newer connection
    std::size_t waiting = 0;
  };
  [[nodiscard]] Counts counts() const;

  struct Conn;

 private:
  void loop();
  void take_incoming();
  void progress(Conn& c);
  void refuse(Conn& c, int status, const std::string& why);
  void expire(Conn& c);
  void read_from(Conn& c);

  HttpLimits limits_;
  Dispatch dispatch_;
  int wake_ = -1;  // eventfd: add() and stop() wake the poll
  mutable std::mutex mutex_;
  std::vector<std::pair<int, std::string>> incoming_;  // guarded by mutex_
  bool stopped_ = false;                               // guarded by mutex_
  std::vector<std::unique_ptr<Conn>> conns_;           // gate thread only
  std::atomic<std::uint64_t> slow_{0}, large_{0}, evicted_{0};
  std::atomic<std::size_t> waiting_{0};
  std::thread thread_;
};

}  // namespace armlab::host::station
