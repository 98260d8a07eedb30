#include "armlab/io/sim_clock.hpp"

#include <fcntl.h>
#include <linux/futex.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>

#include "armlab/common/error.hpp"

namespace armlab::io {

namespace {
constexpr std::uint64_t kMagic = 0x6b636f6c6362616cULL;  // "lablclock" in little-endian bytes
constexpr std::uint32_t kVersion = 1;
constexpr std::int64_t kBusy = std::numeric_limits<std::int64_t>::min();

static_assert(std::atomic<std::int64_t>::is_always_lock_free);
static_assert(std::atomic<std::uint32_t>::is_always_lock_free);
}  // namespace

struct alignas(64) SimSlot {
  std::atomic<std::int32_t> pid;      // 0: free; -1: being claimed
  std::atomic<std::uint32_t> seq;     // futex word: bumped each time the slot is made busy
  std::atomic<std::int64_t> wake;     // kBusy, or the posted time [ns]
  std::atomic<std::uint32_t> driver;  // joined as a driver
  char name[44];
};

struct SimClockPage {
  std::uint64_t magic;
  std::uint32_t version;
  std::int32_t owner_pid;
  alignas(64) std::atomic<std::int64_t> now_ns;
  std::atomic<std::uint32_t> activity;  // futex word the emulator waits on
  std::atomic<std::uint32_t> activity_waiters;
  std::atomic<std::uint32_t> kicks;
  std::atomic<std::uint32_t> drivers;  // drivers present: the clock moves only while one is
  std::atomic<std::int64_t> in_flight;
  std::atomic<std::uint64_t> bus_bytes;
  SimSlot slots[SimClock::kMaxSlots];
};

namespace {

long futex(std::atomic<std::uint32_t>* word, int op, std::uint32_t value,
           const timespec* timeout) noexcept {
  // Shared (not FUTEX_PRIVATE): the word is in a file mapped by several processes.
  return ::syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(word), op, value, timeout, nullptr,
                   0);
}

timespec to_timespec(std::chrono::nanoseconds d) noexcept {
  const auto ns = std::max<std::int64_t>(0, d.count());
  return timespec{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
}

bool process_alive(std::int32_t pid) noexcept {
  if (pid <= 0) return pid == -1;  // being claimed
  return ::kill(pid, 0) == 0 || errno == EPERM;
}

void bump(SimClockPage& p) noexcept {
  p.activity.fetch_add(1);
  if (p.activity_waiters.load() != 0) futex(&p.activity, FUTEX_WAKE, INT32_MAX, nullptr);
}

SimClockPage* map_page(int fd, const std::filesystem::path& path) {
  void* m = ::mmap(nullptr, sizeof(SimClockPage), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  if (m == MAP_FAILED) {
    const int err = errno;
    ::close(fd);
    throw IoError(errno_message("lockstep clock " + path.string() + ": cannot map", err));
  }
  ::close(fd);
  return static_cast<SimClockPage*>(m);
}

}  // namespace

SimClock::SimClock(std::filesystem::path path, SimClockPage* page, bool owner)
    : path_(std::move(path)), page_(page), owner_(owner) {}

SimClock::~SimClock() {
  ::munmap(page_, sizeof(SimClockPage));
  if (owner_) {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
}

std::unique_ptr<SimClock> SimClock::create(const std::filesystem::path& path) {
  // A fresh file (a participant still mapping an old one keeps its own).
  std::error_code ec;
  std::filesystem::remove(path, ec);
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0)
    throw IoError(errno_message("lockstep clock " + path.string() + ": cannot create", errno));
  if (::ftruncate(fd, sizeof(SimClockPage)) != 0) {
    const int err = errno;
    ::close(fd);
    throw IoError(errno_message("lockstep clock " + path.string() + ": cannot size", err));
  }
  SimClockPage* page = map_page(fd, path);  // zero-filled by ftruncate
  page->version = kVersion;
  page->owner_pid = static_cast<std::int32_t>(::getpid());
  for (SimSlot& s : page->slots) s.wake.store(kNoDeadline);
  std::atomic_thread_fence(std::memory_order_seq_cst);
  // The magic last: an attach that sees it sees the rest.
  reinterpret_cast<std::atomic<std::uint64_t>*>(&page->magic)->store(kMagic);
  return std::unique_ptr<SimClock>(new SimClock(path, page, true));
}

std::unique_ptr<SimClock> SimClock::attach(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) {
    throw IoError(errno_message(
        "lockstep clock " + path.string() + ": cannot open (is armlab-hil --lockstep running?)",
        errno));
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || static_cast<std::size_t>(st.st_size) < sizeof(SimClockPage)) {
    ::close(fd);
    throw IoError("lockstep clock " + path.string() + ": " +
                  std::to_string(static_cast<long long>(st.st_size)) + " bytes, a clock has " +
                  std::to_string(sizeof(SimClockPage)));
  }
  SimClockPage* page = map_page(fd, path);
  const std::uint64_t magic = reinterpret_cast<std::atomic<std::uint64_t>*>(&page->magic)->load();
  if (magic != kMagic || page->version != kVersion) {
    ::munmap(page, sizeof(SimClockPage));
    throw IoError("lockstep clock " + path.string() + ": not a clock of this version (magic " +
                  std::to_string(magic) + ", version " + std::to_string(page->version) + ")");
  }
  return std::unique_ptr<SimClock>(new SimClock(path, page, false));
}

std::int64_t SimClock::now_ns() const noexcept {
  return page_->now_ns.load();
}

bool SimClock::owner_alive() const noexcept {
  return process_alive(page_->owner_pid);
}

int SimClock::join(std::string_view name, bool driver) noexcept {
  for (int i = 0; i < kMaxSlots; ++i) {
    SimSlot& s = page_->slots[i];
    std::int32_t expected = 0;
    if (!s.pid.compare_exchange_strong(expected, -1)) continue;
    s.wake.store(kBusy);
    const std::size_t n = std::min(name.size(), sizeof s.name - 1);
    std::memcpy(s.name, name.data(), n);
    s.name[n] = '\0';
    s.driver.store(driver ? 1 : 0);
    if (driver) page_->drivers.fetch_add(1);
    s.pid.store(static_cast<std::int32_t>(::getpid()));
    bump(*page_);
    return i;
  }
  return -1;
}

void SimClock::leave(int slot) noexcept {
  if (slot < 0 || slot >= kMaxSlots) return;
  SimSlot& s = page_->slots[slot];
  s.wake.store(kNoDeadline);
  if (s.driver.exchange(0) != 0) page_->drivers.fetch_sub(1);
  s.pid.store(0);
  bump(*page_);
}

std::uint32_t SimClock::post(int slot, std::int64_t wake_ns) noexcept {
  SimSlot& s = page_->slots[slot];
  const std::uint32_t seq = s.seq.load();
  s.wake.store(wake_ns);
  bump(*page_);
  return seq;
}

bool SimClock::wait(int slot, std::uint32_t seq, std::chrono::nanoseconds wall) noexcept {
  SimSlot& s = page_->slots[slot];
  if (s.wake.load() != kBusy) {
    const timespec ts = to_timespec(wall);
    futex(&s.seq, FUTEX_WAIT, seq, &ts);
  }
  return s.wake.load() == kBusy;
}

void SimClock::kick(int slot) noexcept {
  SimSlot& s = page_->slots[slot];
  s.wake.store(kBusy);
  page_->kicks.fetch_add(1);
  s.seq.fetch_add(1);
  futex(&s.seq, FUTEX_WAKE, INT32_MAX, nullptr);
}

bool SimClock::busy(int slot) const noexcept {
  return page_->slots[slot].wake.load() == kBusy;
}

bool SimClock::sleep_until(int slot, std::int64_t t_ns, const std::atomic<bool>* stop) noexcept {
  while (now_ns() < t_ns) {
    if (stop != nullptr && stop->load()) return false;  // (a kick wakes a sleeper to see it)
    const std::uint32_t seq = post(slot, t_ns);
    while (!wait(slot, seq, std::chrono::milliseconds(100))) {
      if ((stop != nullptr && stop->load()) || !owner_alive()) {
        page_->slots[slot].wake.store(kBusy);
        return false;
      }
    }
  }
  return true;
}

bool SimClock::settle(int slot, std::chrono::nanoseconds wall) const noexcept {
  const auto until = std::chrono::steady_clock::now() + wall;
  // The caller's own process's other threads do not count: they may wait for this one.
  const auto self = static_cast<std::int32_t>(::getpid());
  for (;;) {
    const std::uint32_t seen = page_->activity.load();
    const std::int64_t now = page_->now_ns.load();
    bool quiet = page_->in_flight.load() == 0;
    for (int i = 0; i < kMaxSlots && quiet; ++i) {
      const SimSlot& s = page_->slots[i];
      const std::int32_t pid = s.pid.load();
      if (i == slot || pid == 0 || pid == self) continue;
      // Busy, or due and about to be woken (advance() wakes the slots due one after the
      // other: this one may be the first).
      if (s.wake.load() <= now) quiet = false;
    }
    if (quiet) return true;
    if (std::chrono::steady_clock::now() >= until) return false;
    wait_activity(seen, std::chrono::milliseconds(5));
  }
}

void SimClock::sent(std::int64_t n) noexcept {
  page_->in_flight.fetch_add(n);
  bump(*page_);
}

void SimClock::handled(std::int64_t n) noexcept {
  page_->in_flight.fetch_sub(n);
  bump(*page_);
}

std::int64_t SimClock::in_flight() const noexcept {
  return page_->in_flight.load();
}

void SimClock::bus_written(std::uint64_t bytes) noexcept {
  page_->bus_bytes.fetch_add(bytes);
  bump(*page_);
}

std::uint64_t SimClock::bus_bytes() const noexcept {
  return page_->bus_bytes.load();
}

std::uint32_t SimClock::activity() const noexcept {
  return page_->activity.load();
}

void SimClock::wait_activity(std::uint32_t seen, std::chrono::nanoseconds wall) const noexcept {
  page_->activity_waiters.fetch_add(1);
  if (page_->activity.load() == seen) {
    const timespec ts = to_timespec(wall);
    futex(&page_->activity, FUTEX_WAIT, seen, &ts);
  }
  page_->activity_waiters.fetch_sub(1);
}

SimClock::Advance SimClock::advance(std::uint64_t bus_read,
                                    const std::function<void(std::int64_t)>& step) {
  Advance a;
  SimClockPage& p = *page_;
  a.to = p.now_ns.load();
  if (p.drivers.load() == 0) return a;
  // Read twice around the slots: a message handled (kick, then handled()) or sent and
  // posted between two reads shows in one of them.
  const std::uint32_t kicks = p.kicks.load();
  if (p.in_flight.load() != 0 || bus_read < p.bus_bytes.load()) return a;
  std::int64_t next = kNoDeadline;
  for (const SimSlot& s : p.slots) {
    if (s.pid.load() == 0) continue;
    const std::int64_t w = s.wake.load();
    if (w == kBusy) return a;
    next = std::min(next, w);
  }
  if (p.in_flight.load() != 0 || p.kicks.load() != kicks) return a;
  if (next == kNoDeadline) {
    a.nobody_waits = true;
    return a;
  }
  if (next > a.to) {
    step(next);
    p.now_ns.store(next);
    a.moved = true;
    a.to = next;
  }
  for (SimSlot& s : p.slots) {
    if (s.pid.load() == 0) continue;
    std::int64_t w = s.wake.load();
    if (w == kBusy || w > a.to) continue;
    if (s.wake.compare_exchange_strong(w, kBusy)) {
      s.seq.fetch_add(1);
      futex(&s.seq, FUTEX_WAKE, INT32_MAX, nullptr);
    }
  }
  return a;
}

std::string SimClock::recover(std::chrono::nanoseconds stuck) {
  SimClockPage& p = *page_;
  std::string out;
  for (SimSlot& s : p.slots) {
    const std::int32_t pid = s.pid.load();
    if (pid == 0 || process_alive(pid)) continue;
    out += std::string(out.empty() ? "" : "; ") + "freed the slot of '" + s.name + "' (pid " +
           std::to_string(pid) + " has ended)";
    s.wake.store(kNoDeadline);
    if (s.driver.exchange(0) != 0) p.drivers.fetch_sub(1);
    s.pid.store(0);
  }
  const auto wall = std::chrono::steady_clock::now();
  const std::uint32_t act = p.activity.load();
  const std::int64_t flying = p.in_flight.load();
  bool all_idle = true;
  for (const SimSlot& s : p.slots) {
    if (s.pid.load() != 0 && s.wake.load() == kBusy) all_idle = false;
  }
  if (flying == 0 || !all_idle || act != stuck_activity_) {
    stuck_activity_ = act;
    stuck_since_ = wall;
  } else if (wall - stuck_since_ >= stuck) {
    p.in_flight.fetch_sub(flying);
    out += std::string(out.empty() ? "" : "; ") + "forgot " + std::to_string(flying) +
           " messages in flight for " +
           std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(stuck).count()) +
           " ms with every participant waiting (a client left without reading them)";
    stuck_since_ = wall;
  }
  if (!out.empty()) bump(p);
  return out;
}

std::string SimClock::describe() const {
  const SimClockPage& p = *page_;
  std::string out = "time " + std::to_string(static_cast<double>(p.now_ns.load()) * 1e-9) + " s, " +
                    std::to_string(p.in_flight.load()) + " messages in flight, " +
                    std::to_string(p.bus_bytes.load()) + " bus bytes";
  for (const SimSlot& s : p.slots) {
    if (s.pid.load() == 0) continue;
    const std::int64_t w = s.wake.load();
    out += "; " + std::string(s.name) + ": " +
           (w == kBusy ? std::string("busy")
            : w == kNoDeadline
                ? std::string("waits for a message")
                : "waits until " + std::to_string(static_cast<double>(w) * 1e-9) + " s");
  }
  return out;
}

}  // namespace armlab::io
