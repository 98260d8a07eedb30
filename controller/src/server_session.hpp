// The command server's pieces beside its protocol logic (command_server.cpp): one client's
// state beside its framed session, the sessions' limits, and a rate-limited log. Private to
// armlab::controller; used on the server's thread only.
#pragma once

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>

#include "armlab/common/text.hpp"
#include "armlab/controller/command_server.hpp"
#include "armlab/controller/session_pool.hpp"
#include "armlab/io/framed_server.hpp"
#include "armlab/io/sim_clock.hpp"
#include "controller.pb.h"

namespace armlab::controller::server {

namespace pb = armlab::controller::v1;
using Clock = std::chrono::steady_clock;

inline PoolLimits pool_limits(const ServerLimits& limits) {
  PoolLimits p;
  p.max_waiting = limits.max_waiting;
  p.max_clients = limits.max_clients;
  p.reserved = limits.reserved;
  p.reserved_lifetime = limits.reserved_lifetime;
  return p;
}

inline io::SessionLimits session_limits(const ServerLimits& limits) {
  io::SessionLimits l;
  l.max_message = limits.max_message;
  // A client that stops reading does not make the controller hoard its stream.
  l.max_queued = 512U << 10;
  // No idle deadline: observers may listen without a word once past Hello; a silent
  // commander meets the loop's watchdog, then loses the lock (commander_silence).
  l.idle = std::chrono::milliseconds(0);
  // A backstop only: the pools (SessionPool) close what they have no place for first.
  l.max_sessions = limits.max_waiting + limits.max_clients + limits.reserved + 4;
  l.handshake = limits.hello_deadline;
  return l;
}

// Log lines about refused or dropped connections, at most one a second: an attacker
// opening connections in a loop does not flood the log.
class RateLimitedLog {
 public:
  template <typename... Args>
  void warn(spdlog::format_string_t<Args...> format, Args&&... args) {
    const auto now = Clock::now();
    if (now < next_) return;
    next_ = now + std::chrono::seconds(1);
    spdlog::warn(format, std::forward<Args>(args)...);
  }

 private:
  Clock::time_point next_{};
};

// Incoming messages are parsed into an arena reset after each: no allocation for the
// small ones (Hello, Heartbeat, commands), however many come.
constexpr std::size_t kParseBlock = 16U << 10;  // [bytes]

// What a session in a reserved place may send: enough to stop the arm and to see it stop.
inline bool reserved_may(const pb::ClientMessage& m) {
  switch (m.command_case()) {
    case pb::ClientMessage::kHello:
    case pb::ClientMessage::kAuthenticate:
    case pb::ClientMessage::kHeartbeat:
    case pb::ClientMessage::kSetStreamRate:
    case pb::ClientMessage::kEmergencyStop:
    case pb::ClientMessage::kResetEmergencyStop:
      return true;
    default:
      return false;
  }
}

// One client's protocol state beside its framed session.
struct Client {
  std::shared_ptr<io::FramedSession> session;
  std::uint32_t id = 0;
  bool hello = false;
  bool authenticated = false;  // answered a Challenge (or no token is required)
  std::string nonce;           // the Challenge waiting for its answer; empty when none
  pb::Hello challenged_hello;  // the Hello it answers
  std::string name;
  double rate = 50;  // [Hz]
  Clock::time_point next_stream{};
  io::SimClock* lockstep = nullptr;  // said Hello in lockstep: its messages are counted
  bool reserved = false;             // in a reserved place: may only stop the arm
  bool stepped = false;              // its first Hello has made it younger in the waiting pool
  Clock::time_point backed_up{};     // since when its output has not drained (commander)
  std::int64_t sent_stamp_ns = 0;    // [ns] stamp of the newest JointState sent to it
  std::int64_t read_stamp_ns = 0;    // [ns] the newest it says it has read (Heartbeat); 0: none

  void send(const pb::ServerMessage& m) const {
    if (lockstep != nullptr) lockstep->sent();
    session->send(m);
  }
  // An Ack in `m` (the server's reused message).
  void ack(pb::ServerMessage& m, std::uint64_t seq, bool accepted, pb::ErrorCode code,
           const std::string& message) const {
    pb::Ack* a = m.mutable_ack();
    a->set_sequence(seq);
    a->set_accepted(accepted);
    a->set_code(code);
    a->set_message(valid_utf8(message));  // it may quote what the client sent
    send(m);
  }
};

}  // namespace armlab::controller::server
