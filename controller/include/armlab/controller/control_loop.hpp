// The fixed-rate loop thread: absolute deadlines on its clock (the monotonic clock on the
// arm, the emulator's simulated clock in lockstep), commands in and results, events and
// state out through lock-free handoffs, and the loop's statistics.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "armlab/controller/control_core.hpp"
#include "armlab/controller/realtime.hpp"

namespace armlab::io {
class SimClock;
}  // namespace armlab::io

namespace armlab::controller {

// Where the loop's time comes from. The same loop code runs on either.
class LoopClock {
 public:
  using Clock = std::chrono::steady_clock;
  virtual ~LoopClock() = default;
  [[nodiscard]] virtual Clock::time_point now() noexcept = 0;
  // Sleeps until `t`; false when it gave up because `stop` became true (or, simulated, the
  // clock's owner has gone).
  virtual bool sleep_until(Clock::time_point t, const std::atomic<bool>& stop) noexcept = 0;
  // The monotonic-clock deadline for the bus exchanges of a cycle due to end at `end`.
  [[nodiscard]] virtual Clock::time_point bus_deadline(Clock::time_point end) noexcept = 0;
  // The cycle handed `n` results and events to the server's queues (simulated time counts
  // them in flight until the server has taken them).
  virtual void handed_over(std::size_t n) noexcept = 0;
  // True for simulated time.
  [[nodiscard]] virtual bool simulated() const noexcept = 0;
};

// The arm's: CLOCK_MONOTONIC and clock_nanosleep to absolute deadlines.
class MonotonicClock final : public LoopClock {
 public:
  [[nodiscard]] Clock::time_point now() noexcept override { return Clock::now(); }
  bool sleep_until(Clock::time_point t, const std::atomic<bool>& stop) noexcept override;
  [[nodiscard]] Clock::time_point bus_deadline(Clock::time_point end) noexcept override {
    return end;
  }
  void handed_over(std::size_t) noexcept override {}
  [[nodiscard]] bool simulated() const noexcept override { return false; }
};

// Lockstep: the emulator's simulated clock (io/sim_clock.hpp) through the loop's own slot.
// Its time points are the simulated time plus kEpoch (never the zero time point). Bus
// exchanges keep a deadline on the monotonic clock: the emulator answers at once.
class SimulatedClock final : public LoopClock {
 public:
  static constexpr std::chrono::hours kEpoch{1};
  // The wall time a bus reply is waited for: the emulator answers in no simulated time, but
  // on a loaded machine its process may wait for a core (20 ms was once not enough beside a
  // browser test). A missed read then means a silent servo, never a busy machine.
  static constexpr std::chrono::milliseconds kReplyWallTimeout{250};
  // Joins `clock` as "controller loop"; throws Error when it has no free slot.
  explicit SimulatedClock(io::SimClock& clock);
  ~SimulatedClock() override;
  SimulatedClock(const SimulatedClock&) = delete;
  SimulatedClock& operator=(const SimulatedClock&) = delete;
  [[nodiscard]] Clock::time_point now() noexcept override;
  bool sleep_until(Clock::time_point t, const std::atomic<bool>& stop) noexcept override;
  [[nodiscard]] Clock::time_point bus_deadline(Clock::time_point end) noexcept override;
  void handed_over(std::size_t n) noexcept override;
  [[nodiscard]] bool simulated() const noexcept override { return true; }
  [[nodiscard]] io::SimClock& shared() noexcept { return clock_; }
  // A time point of this clock as the shared clock's time [ns].
  [[nodiscard]] static std::int64_t to_ns(Clock::time_point t) noexcept {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch() - kEpoch)
        .count();
  }

 private:
  io::SimClock& clock_;
  int slot_;
};

struct LoopOptions {
  bool realtime = true;  // try SCHED_FIFO, mlockall and CPU pinning (warnings when refused)
  int priority = 80;     // SCHED_FIFO priority
  int cpu = -1;          // CPU to pin to; -1 = the last one
};

// What the loop publishes each cycle.
struct LoopState {
  std::uint64_t published = 0;  // states published so far (0: the loop has not run yet)
  StateSnapshot state;
  std::uint64_t cycles = 0;
  std::uint64_t overruns = 0;
  double rate = 0;         // [Hz] configured
  double period_mean = 0;  // [s]
  double jitter_p50 = 0;   // [s]
  double jitter_p99 = 0;   // [s]
  double jitter_max = 0;   // [s]
  double work_max = 0;     // [s]
  BusStatistics bus;
  dxl::ParserStats parser;
  bool fast_read = true;
  std::uint64_t consecutive_read_failures = 0;
  std::int64_t first_goal_latency_ns = -1;  // last trajectory: arrival to first goal written
  std::uint64_t extra_done = 0;       // extra exchanges (health, error bits, command steps) made
  std::uint64_t extra_deferred = 0;   // cycles an extra exchange waited for room
  std::uint64_t reads_given_way = 0;  // state reads an overdue extra exchange replaced
};

class ControlLoop {
 public:
  using Clock = std::chrono::steady_clock;

  // `clock`: not owned; nullptr for the monotonic clock.
  ControlLoop(ControlCore& core, LoopOptions options, LoopClock* clock = nullptr);
  ~ControlLoop();
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  void start();
  void stop();
  // Warnings from the real-time setup (read after start()).
  [[nodiscard]] std::vector<std::string> warnings() const;

  // --- producer side (the socket thread) ---
  // A trajectory: fill the slot from prepare_trajectory() (nullptr when every slot is in
  // use), then send its Command; send() prepares the slot (derived velocities) on this
  // thread, so the loop only starts it. A slot not sent is handed out again next time.
  Trajectory* prepare_trajectory() noexcept;
  // `arrival`: when the command's bytes were read (for the command-latency figure). An
  // emergency stop overtakes the commands queued before it.
  bool send(const Command& c, bool with_trajectory, Clock::time_point arrival) noexcept;
  bool send(const Command& c, bool with_trajectory) noexcept {
    return send(c, with_trajectory, clock_->now());
  }
  // The loop's clock (its time points are what client_seen() and send() take).
  [[nodiscard]] LoopClock& clock() noexcept { return *clock_; }
  void client_seen(Clock::time_point when, bool commander_present) noexcept {
    last_client_ns_.store(when.time_since_epoch().count(), std::memory_order_relaxed);
    commander_present_.store(commander_present, std::memory_order_relaxed);
  }
  // --- consumer side ---
  bool pop_result(CommandResult& out) noexcept { return results_.pop(out); }
  bool pop_event(TrajectoryEvent& out) noexcept { return events_.pop(out); }
  // The newest state (call from one thread only).
  const LoopState& latest() noexcept {
    state_.update();
    return state_.front();
  }

 private:
  void run() noexcept;
  void setup_realtime();
  struct Queued;
  // One queued command into the core; returns false when it must wait.
  void take_command(Queued& q, Clock::time_point now, std::int64_t& pending_arrival) noexcept;
  void release(const TrajectoryExecutor* ex) noexcept;
  void publish(const LoopTimer& timer, double& p50, double& p99,
               std::int64_t last_latency) noexcept;

  ControlCore& core_;
  LoopOptions options_;
  MonotonicClock monotonic_;
  LoopClock* clock_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::vector<std::string> warnings_;
  std::atomic<bool> started_{false};

  struct Queued {
    Command command;
    int slot = -1;  // the trajectory's executor, for kTrajectory
    std::int64_t arrival_ns = 0;
  };
  SpscQueue<Queued, 64> commands_;
  SpscQueue<Queued, 8> urgent_;  // emergency stops
  // Trajectory executors: one running in the core, the others queued or being filled. The
  // loop hands free ones back to the socket thread through free_slots_.
  static constexpr std::size_t kSlots = 4;
  std::unique_ptr<std::array<TrajectoryExecutor, kSlots>> slots_;
  SpscQueue<std::uint8_t, kSlots> free_slots_;
  int filling_ = -1;  // the slot the socket thread holds (its side only)
  SpscQueue<CommandResult, 64> results_;
  SpscQueue<TrajectoryEvent, 256> events_;
  LatestValue<LoopState> state_;
  std::uint64_t published_ = 0;  // the loop thread's
  std::atomic<std::int64_t> last_client_ns_{0};
  std::atomic<bool> commander_present_{false};
};

}  // namespace armlab::controller
