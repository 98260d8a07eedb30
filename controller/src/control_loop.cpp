#include "armlab/controller/control_loop.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "armlab/common/error.hpp"
#include "armlab/common/sanitizers.hpp"
#include "armlab/io/sim_clock.hpp"

namespace armlab::controller {

bool MonotonicClock::sleep_until(Clock::time_point t, const std::atomic<bool>&) noexcept {
  const auto ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1000000000);
  ts.tv_nsec = static_cast<long>(ns % 1000000000);
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
  return true;
}

SimulatedClock::SimulatedClock(io::SimClock& clock)
    : clock_(clock), slot_(clock.join("controller loop")) {
  if (slot_ < 0)
    throw Error("lockstep clock " + clock.path().string() + ": no free participant slot");
}

SimulatedClock::~SimulatedClock() {
  clock_.leave(slot_);
}

SimulatedClock::Clock::time_point SimulatedClock::now() noexcept {
  return Clock::time_point(kEpoch + std::chrono::nanoseconds(clock_.now_ns()));
}

bool SimulatedClock::sleep_until(Clock::time_point t, const std::atomic<bool>& stop) noexcept {
  return clock_.sleep_until(slot_, to_ns(t), &stop);
}

SimulatedClock::Clock::time_point SimulatedClock::bus_deadline(Clock::time_point) noexcept {
  return Clock::now() + 8 * kReplyWallTimeout;  // room for a few read timeouts
}

void SimulatedClock::handed_over(std::size_t n) noexcept {
  clock_.sent(static_cast<std::int64_t>(n));
}

ControlLoop::ControlLoop(ControlCore& core, LoopOptions options, LoopClock* clock)
    : core_(core),
      options_(options),
      clock_(clock != nullptr ? clock : &monotonic_),
      slots_(std::make_unique<std::array<TrajectoryExecutor, kSlots>>()) {
  for (std::size_t i = 0; i < kSlots; ++i) (void)free_slots_.push(static_cast<std::uint8_t>(i));
}

ControlLoop::~ControlLoop() {
  stop();
}

std::vector<std::string> ControlLoop::warnings() const {
  return warnings_;
}

void ControlLoop::start() {
  if (thread_.joinable()) return;
  stop_.store(false);
  if (options_.realtime) {
#if ARMLAB_SANITIZED
    warnings_.emplace_back("memory locking skipped: a sanitizer maps too much to lock");
#else
    if (::mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
      warnings_.push_back(std::string("mlockall refused (") + std::strerror(errno) +
                          "): page faults may delay the loop");
    }
#endif
  }
  thread_ = std::thread([this] { run(); });
  // Wait until the thread has tried its scheduling setup, so warnings() is complete.
  while (!started_.load()) std::this_thread::yield();
}

void ControlLoop::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

void ControlLoop::setup_realtime() {
  if (!options_.realtime) return;
  sched_param sp{};
  sp.sched_priority = options_.priority;
  const int err = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &sp);
  if (err != 0) {
    warnings_.push_back("SCHED_FIFO priority " + std::to_string(options_.priority) + " refused (" +
                        std::strerror(err) + "): the loop runs at normal priority");
  }
  const long cpus = ::sysconf(_SC_NPROCESSORS_ONLN);
  const int cpu = options_.cpu >= 0 ? options_.cpu : static_cast<int>(cpus - 1);
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  const int perr = ::pthread_setaffinity_np(::pthread_self(), sizeof set, &set);
  if (perr != 0) {
    warnings_.push_back("pinning to CPU " + std::to_string(cpu) + " refused (" +
                        std::strerror(perr) + ")");
  }
}

Trajectory* ControlLoop::prepare_trajectory() noexcept {
  if (filling_ < 0) {
    std::uint8_t slot = 0;
    if (!free_slots_.pop(slot)) return nullptr;
    filling_ = slot;
  }
  return &(*slots_)[static_cast<std::size_t>(filling_)].edit();
}

bool ControlLoop::send(const Command& c, bool with_trajectory, Clock::time_point arrival) noexcept {
  const bool urgent = c.kind == Command::Kind::kEmergencyStop;
  Queued* q = urgent ? urgent_.prepare() : commands_.prepare();
  if (q == nullptr || (with_trajectory && filling_ < 0)) return false;
  q->command = c;
  q->slot = -1;
  q->arrival_ns = arrival.time_since_epoch().count();
  if (with_trajectory) {
    (*slots_)[static_cast<std::size_t>(filling_)].prepare();
    q->slot = filling_;
    filling_ = -1;
  }
  if (urgent) {
    urgent_.commit();
  } else {
    commands_.commit();
  }
  return true;
}

void ControlLoop::release(const TrajectoryExecutor* ex) noexcept {
  if (ex == nullptr) return;
  const auto index = static_cast<std::size_t>(ex - slots_->data());
  (void)free_slots_.push(static_cast<std::uint8_t>(index));
}

void ControlLoop::take_command(Queued& q, Clock::time_point now,
                               std::int64_t& pending_arrival) noexcept {
  TrajectoryExecutor* ex = q.slot >= 0 ? &(*slots_)[static_cast<std::size_t>(q.slot)] : nullptr;
  const TrajectoryExecutor* before = core_.executor();
  CommandResult r;
  const bool done = core_.command(q.command, ex, now, r);
  if (ex != nullptr) {
    // Accepted: the one it replaced is free; refused: this one is.
    if (core_.executor() == ex) {
      if (before != ex) release(before);
      pending_arrival = q.arrival_ns;
    } else {
      release(ex);
    }
  }
  if (done && results_.push(r)) clock_->handed_over(1);
}

void ControlLoop::run() noexcept {
  setup_realtime();
  started_.store(true);
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(core_.period()));
  LoopTimer timer(core_.period());
  LoopClock& clock = *clock_;
  Clock::time_point next = clock.now() + period;
  Clock::time_point prev_wake{};
  std::int64_t pending_arrival = -1;
  std::int64_t last_latency = -1;
  double p50 = 0;
  double p99 = 0;
  while (!stop_.load(std::memory_order_relaxed)) {
    if (!clock.sleep_until(next, stop_)) break;
    const Clock::time_point wake = clock.now();
    // One command per cycle, and only when its result has room: an emergency stop first,
    // else the next one unless a command is still in progress over cycles.
    if (results_.prepare() != nullptr) {
      if (Queued* q = urgent_.front()) {
        take_command(*q, wake, pending_arrival);
        urgent_.pop();
      } else if (Queued* c = core_.busy() ? nullptr : commands_.front()) {
        take_command(*c, wake, pending_arrival);
        commands_.pop();
      }
    }
    core_.client_seen(
        Clock::time_point(Clock::duration(last_client_ns_.load(std::memory_order_relaxed))),
        commander_present_.load(std::memory_order_relaxed));
    core_.cycle(wake, clock.bus_deadline(next + period));
    const Clock::time_point done = clock.now();
    if (pending_arrival >= 0) {
      last_latency = done.time_since_epoch().count() - pending_arrival;
      pending_arrival = -1;
    }
    std::size_t handed = 0;
    for (CommandResult* slot = results_.prepare(); slot != nullptr && core_.pop_result(*slot);
         slot = results_.prepare()) {
      results_.commit();
      ++handed;
    }
    // Events stay in the core's ring until the server's queue has room for them.
    for (TrajectoryEvent* slot = events_.prepare(); slot != nullptr && core_.pop_event(*slot);
         slot = events_.prepare()) {
      events_.commit();
      ++handed;
    }
    if (handed > 0) clock.handed_over(handed);

    next += period;
    const bool overrun = done > next;
    if (done > next + period) next = done + period;  // lost more than a cycle: start afresh
    if (prev_wake != Clock::time_point{}) {
      timer.record(std::chrono::duration<double>(wake - prev_wake).count(),
                   std::chrono::duration<double>(done - wake).count(), overrun);
    }
    prev_wake = wake;
    publish(timer, p50, p99, last_latency);
  }
}

void ControlLoop::publish(const LoopTimer& timer, double& p50, double& p99,
                          std::int64_t last_latency) noexcept {
  LoopState& s = state_.back();
  s.published = ++published_;
  s.state = core_.state();
  s.cycles = timer.cycles();
  s.overruns = timer.overruns();
  s.rate = 1.0 / core_.period();
  s.period_mean = timer.mean_period();
  if (timer.cycles() % 50 == 1) {  // a scan of the histogram: not every cycle
    p50 = timer.percentile(0.50);
    p99 = timer.percentile(0.99);
  }
  s.jitter_p50 = p50;
  s.jitter_p99 = p99;
  s.consecutive_read_failures = static_cast<std::uint64_t>(core_.consecutive_failures());
  s.jitter_max = timer.jitter_max();
  s.work_max = timer.work_max();
  s.bus = core_.bus().statistics();
  s.parser = core_.bus().parser_statistics();
  s.fast_read = core_.bus().using_fast_read();
  s.first_goal_latency_ns = last_latency;
  s.extra_done = core_.extra_done();
  s.extra_deferred = core_.extra_deferred();
  s.reads_given_way = core_.reads_given_way();
  state_.publish();
}

}  // namespace armlab::controller
