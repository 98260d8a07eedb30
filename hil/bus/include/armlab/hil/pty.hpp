// A pseudo-terminal that the emulator answers on, as a USB serial adapter would appear.
#pragma once

#include <filesystem>
#include <string>

namespace armlab::hil {

class PseudoTerminal {
 public:
  // Opens a pty pair in raw mode; with `link`, makes a symlink there to the slave device
  // (replacing an old symlink, refusing to replace anything else). Throws IoError.
  explicit PseudoTerminal(const std::filesystem::path& link = {});
  ~PseudoTerminal();
  PseudoTerminal(const PseudoTerminal&) = delete;
  PseudoTerminal& operator=(const PseudoTerminal&) = delete;

  [[nodiscard]] int master_fd() const noexcept { return master_; }
  [[nodiscard]] const std::string& slave_path() const noexcept { return slave_path_; }
  [[nodiscard]] const std::filesystem::path& link() const noexcept { return link_; }

 private:
  int master_ = -1;
  int slave_ = -1;  // held open so the master never sees a hang-up between clients
  std::string slave_path_;
  std::filesystem::path link_;
};

}  // namespace armlab::hil
