// The controller's TCP server (ASIO, one thread): armlab.controller.v1 sessions. Clients
// observe state; one at a time holds the command lock (asked for in Hello); a dropped client
// releases it, and a dropped commander's motion is stopped. Sessions are armlab::io framed
// sessions (ServerLimits; 512 KiB unsent output); the messages' meaning is command_codec.hpp's.
//
// Places (session_pool.hpp, docs/command_protocol.md): a session before its Hello waits in a
// pool of max_waiting places, the newest connection taking the place of the oldest when they
// are full, and is closed hello_deadline after its accept; past Hello it takes one of
// max_clients places, or when those are full one of `reserved` places where it may only stop
// the arm (EmergencyStop, ResetEmergencyStop, Heartbeat, SetStreamRate) and is closed after
// reserved_lifetime. So a flood of connections never keeps a client that says Hello from
// stopping the arm.
//
// The emergency stop: taken from any session past Hello (and authentication), with the lock
// or not, and, when the server listens on a loopback address, from any session at all, even
// before its Hello. It latches in the loop until ResetEmergencyStop, which needs the command
// lock or nobody holding it (command_gate.hpp says what the latch refuses).
//
// The commander: one whose unsent output has not drained for commander_stall (it stopped
// reading), or that has sent nothing for commander_silence, loses the lock and the loop stops
// the arm and holds (on the monotonic clock only: in lockstep the clock is the emulator's).
//
// Hostile or broken clients: a message over the size cap is read past without being
// buffered and refused with an Ack (INVALID_ARGUMENT, naming the limit); the session goes
// on. Refusals, evictions and closes are logged (at most once a second) and counted.
// Streaming state reuses its messages and buffers: no allocation per message.
//
// Authentication: given a token, every session (commander or observer) answers a Challenge
// before its Hello counts (common/auth.hpp, proto/controller.proto). It all happens on this
// server's thread: the control loop never sees it.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "armlab/common/arm_config.hpp"
#include "armlab/controller/command_codec.hpp"  // kProtocolVersion
#include "armlab/controller/control_loop.hpp"

namespace armlab::controller {

struct ServerLimits {
  // [bytes] longest ClientMessage: twice the largest legal one (largest_client_message(), a
  // trajectory of kMaxWaypoints waypoints, about 115 KiB), so memory per client stays small.
  std::size_t max_message = 256U << 10;
  std::size_t max_clients = 8;   // sessions past Hello (regular places)
  std::size_t max_waiting = 64;  // sessions before their Hello; the newest evicts the oldest
  std::size_t reserved = 2;      // places past Hello, for stopping the arm, when all are taken
  // A connection that has not completed Hello this long after it was accepted is closed.
  std::chrono::milliseconds hello_deadline{1000};
  std::chrono::milliseconds reserved_lifetime{10000};  // a reserved session is closed after it
  // The commander loses the lock when its output has not drained this long, or it has sent
  // nothing this long (heartbeats stopped).
  std::chrono::milliseconds commander_stall{2000};
  std::chrono::milliseconds commander_silence{3000};
};
static_assert(2 * largest_client_message() <= ServerLimits{}.max_message,
              "the message cap must leave room for the largest legal trajectory");

class CommandServer {
 public:
  // Listens on host:port (0 picks a free port). Throws IoError. A non-empty `token` is
  // the shared secret every client must prove.
  CommandServer(const ArmConfig& config, ControlLoop& loop, const std::string& host,
                std::uint16_t port, ServerLimits limits = {}, std::string token = {});
  ~CommandServer();
  CommandServer(const CommandServer&) = delete;
  CommandServer& operator=(const CommandServer&) = delete;

  [[nodiscard]] std::uint16_t port() const noexcept;
  void stop();

  // Counters (any thread): connections closed at once beyond every place (a backstop the
  // pools keep from being reached); sessions closed without Hello in time; waiting sessions
  // that gave way to a newer connection; messages over the size cap refused; commanders that
  // lost the lock for not reading or falling silent.
  [[nodiscard]] std::uint64_t refused_connections() const noexcept;
  [[nodiscard]] std::uint64_t hello_timeouts() const noexcept;
  [[nodiscard]] std::uint64_t evicted_sessions() const noexcept;
  [[nodiscard]] std::uint64_t oversized_messages() const noexcept;
  [[nodiscard]] std::uint64_t lock_losses() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armlab::controller
