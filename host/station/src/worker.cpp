#include "worker.hpp"

#include <spdlog/spdlog.h>

#include <future>
#include <memory>

#include "armlab/common/error.hpp"
#include "armlab/host/clients/host_clock.hpp"

namespace armlab::host::station {

namespace {
// An idle worker looks at its queue again after this long (a kick wakes it sooner).
constexpr std::chrono::seconds kIdle{60};
}  // namespace

ClockWorker::ClockWorker(std::string name) : name_(std::move(name)) {
  thread_ = std::thread([this] { loop(); });
}

ClockWorker::~ClockWorker() {
  stop();
}

void ClockWorker::post(std::function<void()> task) {
  const std::lock_guard lock(mutex_);
  queue_.push_back(std::move(task));
  cv_.notify_all();
  clock::kick(waiters_);
}

nlohmann::json ClockWorker::run(std::function<nlohmann::json()> task) {
  auto promise = std::make_shared<std::promise<nlohmann::json>>();
  auto answer = promise->get_future();
  post([promise, task = std::move(task)] {
    try {
      promise->set_value(task());
    } catch (...) {
      promise->set_exception(std::current_exception());
    }
  });
  return answer.get();
}

void ClockWorker::stop() {
  {
    const std::lock_guard lock(mutex_);
    if (stopping_ && !thread_.joinable()) return;
    stopping_ = true;
    cv_.notify_all();
    clock::kick(waiters_);
  }
  if (thread_.joinable()) thread_.join();
  const std::lock_guard lock(mutex_);
  queue_.clear();
}

void ClockWorker::loop() {
  std::unique_lock lock(mutex_);
  while (!stopping_) {
    try {
      (void)clock::wait_for(lock, cv_, waiters_, kIdle,
                            [&] { return stopping_ || !queue_.empty(); });
    } catch (const IoError& e) {
      // The lockstep clock's owner has gone: nothing more will run on simulated time.
      spdlog::warn("station {}: {}", name_, e.what());
      return;
    }
    if (stopping_ || queue_.empty()) continue;
    auto task = std::move(queue_.front());
    queue_.pop_front();
    lock.unlock();
    try {
      task();
    } catch (const std::exception& e) {  // a posted task answers for itself; this is a last guard
      spdlog::error("station {}: {}", name_, e.what());
    }
    lock.lock();
  }
}

}  // namespace armlab::host::station
