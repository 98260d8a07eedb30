// The controller's TCP server (ASIO, one thread): armlab.controller.v1 sessions. Any
// number of clients up to ServerLimits::max_clients observe state; one at a time holds the
// command lock (asked for in Hello); a dropped client releases it, and a dropped
// commander's motion is stopped. Sessions are armlab::io framed sessions (ServerLimits; 512
// KiB unsent output, no idle deadline once past Hello); the messages' meaning is
// command_codec.hpp's.
//
// Hostile or broken clients: a message over the size cap is read past without being
// buffered and refused with an Ack (INVALID_ARGUMENT, naming the limit); the session goes
// on. A connection beyond max_clients is closed at once, one that has not completed Hello
// within the deadline is closed; both are logged (at most once a second) and counted.
// Streaming state reuses its messages and buffers: no allocation per message.
//
// Authentication: given a token, every session (commander or observer) answers a Challenge
// before its Hello counts (common/auth.hpp, proto/controller.proto); a session that has not
// authenticated by the Hello deadline is closed. It all happens on this server's thread: the
// control loop never sees it.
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
  std::size_t max_clients = 8;  // sessions at once; a connection beyond is closed at once
  // A connection that has not completed Hello this long after it was accepted is closed.
  std::chrono::milliseconds hello_deadline{2000};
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

  // Counters (any thread): connections closed at once beyond max_clients; sessions closed
  // without Hello in time; messages over the size cap refused.
  [[nodiscard]] std::uint64_t refused_connections() const noexcept;
  [[nodiscard]] std::uint64_t hello_timeouts() const noexcept;
  [[nodiscard]] std::uint64_t oversized_messages() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armlab::controller
