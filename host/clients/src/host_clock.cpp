#include "armlab/host/clients/host_clock.hpp"

#include <algorithm>
#include <atomic>
#include <thread>

#include "armlab/common/error.hpp"
#include "armlab/io/sim_clock.hpp"

namespace armlab::host::clock {

namespace {

std::unique_ptr<io::SimClock> g_clock;      // the mapping, for the process's life
std::atomic<io::SimClock*> g_sim{nullptr};  // set once, before other threads wait
const auto g_start = std::chrono::steady_clock::now();

// A thread's slot, left when the thread ends.
struct ThreadSlot {
  int slot = -1;
  ThreadSlot() = default;
  ThreadSlot(const ThreadSlot&) = delete;
  ThreadSlot& operator=(const ThreadSlot&) = delete;
  ~ThreadSlot() {
    if (io::SimClock* c = g_sim.load(); c != nullptr && slot >= 0) c->leave(slot);
  }
};
thread_local ThreadSlot t_slot;

io::SimClock& gone_check(io::SimClock& c) {
  if (!c.owner_alive())
    throw IoError("lockstep clock " + c.path().string() + ": armlab-hil, which owns it, has ended");
  return c;
}

}  // namespace

void use_lockstep(const std::filesystem::path& path) {
  if (g_sim.load() != nullptr) return;
  g_clock = io::SimClock::attach(path);
  const int slot = g_clock->join("host", true);
  if (slot < 0) throw Error("lockstep clock " + path.string() + ": no free participant slot");
  t_slot.slot = slot;
  g_sim.store(g_clock.get());
}

void use_monotonic() {
  io::SimClock* c = g_sim.exchange(nullptr);
  if (c == nullptr) return;
  if (t_slot.slot >= 0) c->leave(t_slot.slot);
  t_slot.slot = -1;
  g_clock.reset();
}

io::SimClock* simulated() noexcept {
  return g_sim.load();
}

int my_slot() {
  io::SimClock* c = g_sim.load();
  if (c == nullptr) return -1;
  if (t_slot.slot < 0) {
    t_slot.slot = c->join("host thread");
    if (t_slot.slot < 0)
      throw Error("lockstep clock " + c->path().string() + ": no free participant slot");
  }
  return t_slot.slot;
}

double now() {
  if (io::SimClock* c = g_sim.load()) return c->now();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - g_start).count();
}

bool sleep_for(std::chrono::duration<double> d, const std::atomic<bool>* stop) {
  io::SimClock* c = g_sim.load();
  if (c == nullptr) {
    std::this_thread::sleep_for(d);
    return true;
  }
  const auto ns = static_cast<std::int64_t>(d.count() * 1e9);
  if (c->sleep_until(my_slot(), c->now_ns() + ns, stop)) {
    detail::settle();
    return true;
  }
  if (stop != nullptr && stop->load()) return false;
  (void)gone_check(*c);
  return false;
}

void kick(const std::vector<int>& waiters) noexcept {
  io::SimClock* c = g_sim.load();
  if (c == nullptr) return;
  for (const int s : waiters) c->kick(s);
}

namespace detail {

std::int64_t now_ns() noexcept {
  io::SimClock* c = g_sim.load();
  return c != nullptr ? c->now_ns() : 0;
}

void settle() {
  io::SimClock& c = *g_sim.load();
  // Bounded: a participant stuck busy (a dead process) must not hang the host; the
  // emulator frees its slot within seconds.
  if (!c.settle(my_slot(), std::chrono::seconds(10)))
    throw IoError("lockstep clock " + c.path().string() +
                  ": the others stay busy for 10 s: " + c.describe());
}

void wait_step(std::unique_lock<std::mutex>& lock, std::vector<int>& waiters,
               std::int64_t deadline_ns) {
  io::SimClock& c = *g_sim.load();
  const int slot = my_slot();
  const std::uint32_t seq = c.post(slot, deadline_ns);
  waiters.push_back(slot);
  lock.unlock();
  bool gone = false;
  while (!c.wait(slot, seq, std::chrono::milliseconds(100))) {
    if (!c.owner_alive()) {
      gone = true;
      break;
    }
  }
  lock.lock();
  waiters.erase(std::find(waiters.begin(), waiters.end(), slot));
  if (gone) (void)gone_check(c);
}

}  // namespace detail

}  // namespace armlab::host::clock
