#include "armlab/controller/command_lock.hpp"

namespace armlab::controller {

bool CommandLock::claim(std::uint32_t session) noexcept {
  if (holder_ != 0 && holder_ != session) return false;
  holder_ = session;
  return true;
}

bool CommandLock::release(std::uint32_t session) noexcept {
  if (!held_by(session)) return false;
  holder_ = 0;
  return true;
}

std::string CommandLock::refusal(const std::string& holder_name) const {
  if (holder_ == 0) return "commands need the command lock: send Hello with command = true";
  return "the command lock is held by '" + holder_name + "'";
}

std::string CommandLock::held(const std::string& holder_name) {
  return "the command lock is held by '" + holder_name + "'; connected as an observer";
}

}  // namespace armlab::controller
