// What every operation hears from its caller: a line of progress to pass on (the CLI
// prints it, the station logs it), and a flag that stops it at its next step (the station's
// Stop and emergency stop). An operation stopped so throws Cancelled.
#pragma once

#include <atomic>
#include <functional>
#include <string>

#include "armlab/common/error.hpp"

namespace armlab::host::ops {

class Cancelled : public Error {
 public:
  using Error::Error;
};

struct Hooks {
  std::function<void(const std::string&)> progress;  // may be empty
  const std::atomic<bool>* cancel = nullptr;         // may be null: never cancelled

  [[nodiscard]] bool cancelled() const noexcept { return cancel != nullptr && cancel->load(); }
  void say(const std::string& line) const {
    if (progress) progress(line);
  }
  // Throws Cancelled ("WHAT: stopped by the operator") when the flag is up.
  void check(const std::string& what) const {
    if (cancelled()) throw Cancelled(what + ": stopped by the operator");
  }
};

}  // namespace armlab::host::ops
