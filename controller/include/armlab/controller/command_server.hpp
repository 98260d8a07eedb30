// The controller's TCP server (ASIO, one thread): armlab.controller.v1 sessions. Any
// number of clients observe state; one at a time holds the command lock (asked for in
// Hello); a dropped client releases it, and a dropped commander's motion is stopped.
// Sessions are armlab::io framed sessions (4 MiB per message, 512 KiB unsent output, no idle
// deadline); the messages' meaning is command_codec.hpp's.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "armlab/common/arm_config.hpp"
#include "armlab/controller/command_codec.hpp"  // kProtocolVersion
#include "armlab/controller/control_loop.hpp"

namespace armlab::controller {

class CommandServer {
 public:
  // Listens on host:port (0 picks a free port). Throws IoError.
  CommandServer(const ArmConfig& config, ControlLoop& loop, const std::string& host,
                std::uint16_t port);
  ~CommandServer();
  CommandServer(const CommandServer&) = delete;
  CommandServer& operator=(const CommandServer&) = delete;

  [[nodiscard]] std::uint16_t port() const noexcept;
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armlab::controller
