// The command lock: of all the sessions connected to the command server, one at a time may
// command (trajectories, torque, gripper, reboots); the others observe. A session asks for
// it in its Hello; it is released when that session says Hello again as an observer or
// leaves. What a session may send without it (heartbeats, its stream rate, an emergency
// stop) is the server's; what the loop then takes in which state is the CommandGate's.
//
// Owns: the holder's session id (0: free). Inputs: claims and releases by session id.
// Outputs: whether a claim is granted, who holds the lock, and the words of a refusal.
// Used on the server's thread only; no bus, no allocation except the refusal's text.
#pragma once

#include <cstdint>
#include <string>

namespace armlab::controller {

class CommandLock {
 public:
  // Granted when the lock is free or `session` holds it already.
  [[nodiscard]] bool claim(std::uint32_t session) noexcept;
  // True when `session` held the lock (it is free now): the loop must stop its motion.
  [[nodiscard]] bool release(std::uint32_t session) noexcept;
  [[nodiscard]] bool held_by(std::uint32_t session) const noexcept {
    return session != 0 && holder_ == session;
  }
  [[nodiscard]] std::uint32_t holder() const noexcept { return holder_; }  // 0: free

  // Why a command of a session without the lock is refused, naming the holder (`holder_name`,
  // when there is one).
  [[nodiscard]] std::string refusal(const std::string& holder_name) const;
  // Why a Hello asking for the lock is refused.
  [[nodiscard]] static std::string held(const std::string& holder_name);

 private:
  std::uint32_t holder_ = 0;
};

}  // namespace armlab::controller
