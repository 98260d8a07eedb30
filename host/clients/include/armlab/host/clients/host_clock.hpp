// The host's time: the monotonic clock, or in lockstep (armlab-host --lockstep PATH) the
// emulator's simulated clock (io/sim_clock.hpp). Every wait and timeout of the host goes
// through here, so that one program runs in either time.
//
// In lockstep each thread that waits has a participant slot on the shared clock (the main
// thread's, the driver's, from use_lockstep(); others' on their first wait, freed when the
// thread ends). A thread holds the clock while it works and lets go only inside these
// waits: what the host computes takes no simulated time, and the clock never runs ahead of
// a decision. A thread that delivers what another waits for (a reader thread) kicks the
// waiter's slot, under the lock the waiter waits with, before it counts the message handled.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <vector>

namespace armlab::io {
class SimClock;
}  // namespace armlab::io

namespace armlab::host {

namespace clock {

// From now on this process runs on the simulated clock at `path`; the calling thread joins
// as its driver. Throws IoError (no clock there) or Error (no free slot).
void use_lockstep(const std::filesystem::path& path);
// Back to the monotonic clock, the calling thread's slot left (tests that run lockstep and
// real-time cases in one process; no other thread may be waiting on the clock).
void use_monotonic();
// The shared clock in lockstep, nullptr on the monotonic clock.
[[nodiscard]] io::SimClock* simulated() noexcept;

// [s] since an arbitrary start: monotonic, or simulated.
[[nodiscard]] double now();
// Sleeps `d` on this clock. In lockstep a kick to the thread's slot with `stop` set ends it
// early (false); true when the time has passed.
bool sleep_for(std::chrono::duration<double> d, const std::atomic<bool>* stop = nullptr);

// The calling thread's slot in lockstep (joining on first use); throws Error when none is
// free.
[[nodiscard]] int my_slot();

// Waits under `lock` until `ready()` or `timeout` has passed on this clock; returns
// ready(). On the monotonic clock: `cv.wait_for`. In lockstep the thread's slot waits
// (listed in `waiters` meanwhile, for the kicker) until kicked or its deadline comes.
// Throws IoError when the emulator owning the clock has gone.
template <typename Ready>
bool wait_for(std::unique_lock<std::mutex>& lock, std::condition_variable& cv,
              std::vector<int>& waiters, std::chrono::nanoseconds timeout, Ready ready);

// Kicks every slot in `waiters` (call under the waiters' lock); no-op on the monotonic clock.
void kick(const std::vector<int>& waiters) noexcept;

namespace detail {
// One lockstep wait step: posts `deadline_ns`, unlocks, sleeps until kicked or due, locks.
void wait_step(std::unique_lock<std::mutex>& lock, std::vector<int>& waiters,
               std::int64_t deadline_ns);
[[nodiscard]] std::int64_t now_ns() noexcept;
// Once awake: waits until the rest of the system is quiet (SimClock::settle), so that what
// this thread sees next is the same in every run. Throws IoError after 10 s.
void settle();
}  // namespace detail

template <typename Ready>
bool wait_for(std::unique_lock<std::mutex>& lock, std::condition_variable& cv,
              std::vector<int>& waiters, std::chrono::nanoseconds timeout, Ready ready) {
  if (simulated() == nullptr) return cv.wait_for(lock, timeout, ready);
  const std::int64_t deadline = detail::now_ns() + timeout.count();
  while (!ready() && detail::now_ns() < deadline) detail::wait_step(lock, waiters, deadline);
  // Whether it waited or found what it waits for already there (on a loaded machine the
  // answer may beat the wait), the rest of what happened until now is delivered first.
  lock.unlock();
  detail::settle();
  lock.lock();
  return ready();
}

}  // namespace clock

}  // namespace armlab::host
