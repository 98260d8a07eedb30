// The station's HTTP server: cpp-httplib's routing and responses, with its own connection
// handling. httplib's listening thread accepts; each connection goes to the Gate (gate.hpp)
// until its whole request is in; the request then runs on its lane's threads:
//
//   lane     threads (HttpLimits)   serves
//   page     page_threads (8)       GET: the page, frames (each may wait 1 s), queries
//   command  command_threads (2)    POST /api/command/NAME
//   stop     stop_threads (1)       POST /api/command/emergency-stop, nothing else
//   events   event_streams (8)      GET /api/events, one stream per thread while it lasts
//
// An events request beyond event_streams runs on the page lane, where the route refuses it
// (on_events_lane() false: 503). After the answer the connection goes back to the gate for
// its next request (keep-alive), unless it asked to close or the write failed.
#pragma once

#include <httplib.h>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include "gate.hpp"

namespace armlab::host::station {

// True on a thread of the events lane: the one place an events stream may run.
[[nodiscard]] bool on_events_lane() noexcept;

class StationServer : public httplib::Server {
 public:
  explicit StationServer(const HttpLimits& limits);
  ~StationServer() override;
  StationServer(const StationServer&) = delete;
  StationServer& operator=(const StationServer&) = delete;

  // Stops listening and closes the connections waiting in the gate (any thread, also a
  // signal handler's); the lanes' threads end, their requests answered, in the destructor.
  void shut();
  // Lets `backlog` connections wait for the accept (httplib listens with 5: a burst of
  // connections, or a flood, would drop the SYN of an emergency stop for a second or more).
  void widen_backlog(int backlog);
  [[nodiscard]] Gate::Counts gate_counts() const { return gate_.counts(); }
  [[nodiscard]] std::size_t event_streams() const noexcept { return events_busy_.load(); }

 private:
  struct LaneThreads {
    std::mutex mutex;
    std::condition_variable cv;
    std::deque<GateRequest> queue;
    std::vector<std::thread> threads;
  };

  // httplib calls this on its listening thread for each accepted connection.
  bool process_and_close_socket(socket_t sock) override;
  void dispatch(GateRequest r);
  void work(LaneThreads& lane, Lane kind);
  void serve(GateRequest r);

  HttpLimits limits_;
  std::atomic<bool> shut_{false};
  std::atomic<std::size_t> events_busy_{0};
  LaneThreads lanes_[4];  // by Lane
  Gate gate_;             // last: destroyed (stopped) first
};

}  // namespace armlab::host::station
