// The lockstep clock: simulated time shared by armlab-hil, armlab-controller and
// armlab-host through a small file mapped into each (`--lockstep PATH`).
//
// armlab-hil owns the clock and is the only one that moves it. Every thread whose timing
// matters is a participant with a slot: it is busy while it works and, when it waits,
// posts the simulated time it waits for (or none: it waits for a message). The clock moves
// only when the system is quiet:
//   - no participant is busy;
//   - no message between the programs is in flight: a sender counts a message before it
//     writes it (sent()), its receiver after it has handled it (handled()), having first
//     made the thread that waits for it busy (kick());
//   - the emulator has read every byte the controller wrote to the servo bus
//     (bus_written()).
// It then jumps to the earliest posted time, the emulator steps its physics there, and the
// participants due are made busy and woken. So the system runs as fast as the CPU allows,
// and the same scene, seed and commands give the same run.
//
// Linux only: the file is mapped shared and threads sleep on futexes in it, across
// processes. Nothing here allocates or throws after create()/attach(): the controller's
// loop uses it inside its cycle.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

namespace armlab::io {

struct SimClockPage;  // the mapped file's layout (sim_clock.cpp)

class SimClock {
 public:
  static constexpr int kMaxSlots = 16;
  static constexpr std::int64_t kNoDeadline = INT64_MAX;  // posted: wakes on a kick only

  // The emulator: makes (or replaces) the file at `path`, time 0. Throws IoError.
  static std::unique_ptr<SimClock> create(const std::filesystem::path& path);
  // The others: maps the file the emulator made. Throws IoError naming the path and why.
  static std::unique_ptr<SimClock> attach(const std::filesystem::path& path);
  ~SimClock();
  SimClock(const SimClock&) = delete;
  SimClock& operator=(const SimClock&) = delete;

  [[nodiscard]] std::int64_t now_ns() const noexcept;
  [[nodiscard]] double now() const noexcept { return static_cast<double>(now_ns()) * 1e-9; }
  [[nodiscard]] const std::filesystem::path& path() const noexcept { return path_; }
  // False once the emulator that owns the clock has gone (its process ended).
  [[nodiscard]] bool owner_alive() const noexcept;

  // --- participants ----------------------------------------------------------------------
  // A slot for one thread, busy from the start; -1 when all are taken. Freed by leave()
  // (and by the emulator when the process holding it has died). The clock moves only while
  // a `driver` (the host that runs the task) is there: what runs before it and between two
  // drivers does not depend on how long the programs took to start.
  [[nodiscard]] int join(std::string_view name, bool driver = false) noexcept;
  void leave(int slot) noexcept;
  // Posts that slot `slot` waits until `wake_ns` (kNoDeadline: for a kick) and returns the
  // sequence to pass to wait(). Call from the slot's own thread while it is busy; where
  // another thread kicks it, hold the lock the kicker holds.
  [[nodiscard]] std::uint32_t post(int slot, std::int64_t wake_ns) noexcept;
  // Sleeps until the slot is made busy again (its time came, or a kick) or `wall` passes;
  // true when it is busy.
  bool wait(int slot, std::uint32_t seq, std::chrono::nanoseconds wall) noexcept;
  // Makes the slot busy and wakes its thread (a message for it has arrived).
  void kick(int slot) noexcept;
  [[nodiscard]] bool busy(int slot) const noexcept;
  // post() then wait() until the clock reaches `t_ns`, or `stop` becomes true, or the
  // owner has gone. Returns true when the time has come.
  bool sleep_until(int slot, std::int64_t t_ns, const std::atomic<bool>* stop = nullptr) noexcept;

  // Waits (on the wall clock, `wall` at most) until every participant of the other
  // processes is waiting and no message is in flight: everything due at this time has happened and
  // been delivered, so what the caller sees next is the same in every run. Returns false on the
  // timeout.
  bool settle(int slot, std::chrono::nanoseconds wall) const noexcept;

  // --- messages and bus bytes --------------------------------------------------------------
  void sent(std::int64_t n = 1) noexcept;
  void handled(std::int64_t n = 1) noexcept;
  [[nodiscard]] std::int64_t in_flight() const noexcept;
  void bus_written(std::uint64_t bytes) noexcept;
  [[nodiscard]] std::uint64_t bus_bytes() const noexcept;

  // --- the emulator's side -------------------------------------------------------------------
  // Bumped by every post, send, handled and bus write: what the emulator waits on.
  [[nodiscard]] std::uint32_t activity() const noexcept;
  void wait_activity(std::uint32_t seen, std::chrono::nanoseconds wall) const noexcept;
  struct Advance {
    bool moved = false;         // the clock moved (to `to`)
    std::int64_t to = 0;        // [ns]
    bool nobody_waits = false;  // quiet, but no participant posted a time
  };
  // When the system is quiet (see above; `bus_read` is what the emulator has read of the
  // bus), moves the clock to the earliest posted time, calling `step(to_ns)` first so that
  // the world is there when the participants wake; then wakes those due.
  Advance advance(std::uint64_t bus_read, const std::function<void(std::int64_t)>& step);
  // Frees slots whose process has died and, when messages have stayed in flight with
  // nothing else going on for `stuck` (a client that left without reading), forgets them.
  // Returns a line saying what it did, empty when nothing.
  std::string recover(std::chrono::nanoseconds stuck);
  // "controller loop: waits until 12.345 s; host: busy; ...": for a stall's diagnosis.
  [[nodiscard]] std::string describe() const;

 private:
  SimClock(std::filesystem::path path, SimClockPage* page, bool owner);
  std::filesystem::path path_;
  SimClockPage* page_;
  bool owner_;
  std::uint32_t stuck_activity_ = 0;  // recover(): activity when in-flight messages were seen
  std::chrono::steady_clock::time_point stuck_since_{};
};

}  // namespace armlab::io
