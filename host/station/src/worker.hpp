// A thread that runs the tasks handed to it one after another, waiting for them on the host
// clock (clients/host_clock.hpp): in lockstep it is a participant that lets the simulated
// time go on while it is idle, and the threads that hand it work (HTTP's) never touch the
// clock themselves. Tasks are run in the order given; stop() ends the thread after the
// task in progress, and tasks still queued are dropped (a caller of run() then gets
// std::future_error).
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

namespace armlab::host::station {

class ClockWorker {
 public:
  explicit ClockWorker(std::string name);
  ~ClockWorker();
  ClockWorker(const ClockWorker&) = delete;
  ClockWorker& operator=(const ClockWorker&) = delete;

  // Queues `task` and returns at once.
  void post(std::function<void()> task);
  // Runs `task` on the worker and returns its answer, or rethrows what it threw.
  nlohmann::json run(std::function<nlohmann::json()> task);
  void stop();

 private:
  void loop();

  std::string name_;
  std::mutex mutex_;  // guards below
  std::condition_variable cv_;
  std::vector<int> waiters_;  // lockstep: the worker's slot while it waits
  std::deque<std::function<void()>> queue_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace armlab::host::station
