// Where the command server's sessions stand: the places a connection may take, so that no
// flood of connections keeps a client that says Hello from stopping the arm.
//
//   waiting   accepted, Hello (and Authenticate, when a token is required) not done yet: at
//             most max_waiting. When they are all taken a new connection takes the place of
//             a waiting session, which is closed: one that broke the protocol (marked) first,
//             else the one whose last step (its accept, or a Hello: touched) is oldest. A
//             client that goes through Hello at once is then never the one that gives way,
//             however many connections come and sit. (The server closes a waiting session at
//             its Hello deadline too.)
//   regular   past Hello: at most max_clients, observers and the commander alike. A waiting
//             session never takes one, so it never keeps one from a client past Hello.
//   reserved  past Hello while every regular place is taken: at most `reserved`. The server
//             lets such a session only stop the arm (and reset the stop) and closes it
//             reserved_lifetime after its Hello; when they are all taken, the newest takes
//             the place of the oldest. So a client past Hello always gets in to stop the arm,
//             and a reserved place is never held for long.
//
// Owns: each open session's place and since when it holds it. Inputs: connections opened,
// Hellos done, sessions closed, the time. Outputs: each session's place, which session gives
// way to a newcomer, and which reserved ones are past their lifetime. Pure (no I/O); used on
// the server's thread only, never in the control cycle.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace armlab::controller {

struct PoolLimits {
  std::size_t max_waiting = 64;  // sessions before their Hello
  std::size_t max_clients = 8;   // regular places past Hello
  std::size_t reserved = 2;      // places past Hello for stopping the arm when those are full
  std::chrono::milliseconds reserved_lifetime{10000};  // a reserved session is closed after it
};

class SessionPool {
 public:
  using Clock = std::chrono::steady_clock;
  enum class Place : std::uint8_t { kNone, kWaiting, kRegular, kReserved };

  explicit SessionPool(PoolLimits limits) : limits_(limits) {}

  // Connection `id` waits for its Hello. Returns the session whose place it took (to be
  // closed), 0 when there was room. With max_waiting 0 nobody waits: it returns `id` itself.
  [[nodiscard]] std::uint32_t open(std::uint32_t id, Clock::time_point now);
  // A waiting session made a step (a well-formed Hello): it is younger for eviction.
  void touch(std::uint32_t id, Clock::time_point now) noexcept;
  // A waiting session broke the protocol (a message that does not parse, a command before
  // Hello, a proof that does not answer): it is the first to give way.
  void mark(std::uint32_t id) noexcept;
  // Session `id` has done its Hello: its place (kRegular, else kReserved), and in `evicted`
  // the reserved session whose place it took (to be closed; 0 when none). A session past
  // Hello already keeps its place; an unknown one gets kNone.
  [[nodiscard]] Place admit(std::uint32_t id, Clock::time_point now, std::uint32_t& evicted);
  // The session has closed (nothing happens for one not here).
  void close(std::uint32_t id) noexcept;

  [[nodiscard]] Place place(std::uint32_t id) const noexcept;
  [[nodiscard]] std::size_t count(Place p) const noexcept;
  // The oldest reserved session past reserved_lifetime at `now` (to be closed); 0 when none.
  [[nodiscard]] std::uint32_t expired(Clock::time_point now) const noexcept;
  [[nodiscard]] const PoolLimits& limits() const noexcept { return limits_; }

 private:
  struct Entry {
    std::uint32_t id = 0;
    Place place = Place::kNone;
    Clock::time_point since{};
    bool marked = false;
  };
  // The entry of the session in `p` to give way first: a marked one, else the oldest
  // (entries_.end() when none).
  [[nodiscard]] std::vector<Entry>::iterator oldest(Place p);
  [[nodiscard]] Entry* entry(std::uint32_t id) noexcept;
  [[nodiscard]] std::vector<Entry>::const_iterator find(std::uint32_t id) const noexcept;

  PoolLimits limits_;
  std::vector<Entry> entries_;  // every open session, in no order
};

}  // namespace armlab::controller
