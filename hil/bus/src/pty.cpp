#include "armlab/hil/pty.hpp"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <system_error>

#include "armlab/common/error.hpp"

namespace armlab::hil {

PseudoTerminal::PseudoTerminal(const std::filesystem::path& link) {
  master_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (master_ < 0) throw IoError(errno_message("posix_openpt", errno));
  if (::grantpt(master_) != 0 || ::unlockpt(master_) != 0) {
    const int err = errno;
    ::close(master_);
    throw IoError(errno_message("grantpt/unlockpt", err));
  }
  char name[128] = {};
  if (::ptsname_r(master_, name, sizeof name) != 0) {
    const int err = errno;
    ::close(master_);
    throw IoError(errno_message("ptsname_r", err));
  }
  slave_path_ = name;
  slave_ = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (slave_ < 0) {
    const int err = errno;
    ::close(master_);
    throw IoError(errno_message("open " + slave_path_, err));
  }
  // Raw bytes both ways: no echo, no line editing, no CR/LF translation.
  termios tio{};
  ::tcgetattr(slave_, &tio);
  ::cfmakeraw(&tio);
  ::cfsetispeed(&tio, B1000000);
  ::cfsetospeed(&tio, B1000000);
  ::tcsetattr(slave_, TCSANOW, &tio);
  const int flags = ::fcntl(master_, F_GETFL);
  ::fcntl(master_, F_SETFL, flags | O_NONBLOCK);

  if (!link.empty()) {
    std::error_code ec;
    const auto status = std::filesystem::symlink_status(link, ec);
    if (std::filesystem::exists(status) || std::filesystem::is_symlink(status)) {
      if (!std::filesystem::is_symlink(status)) {
        ::close(slave_);
        ::close(master_);
        throw IoError("--link " + link.string() +
                      ": exists and is not a symlink; not replacing it");
      }
      spdlog::debug("pty: replacing the old symlink {}", link.string());
      std::filesystem::remove(link, ec);
    }
    std::filesystem::create_symlink(slave_path_, link, ec);
    if (ec) {
      ::close(slave_);
      ::close(master_);
      throw IoError("--link " + link.string() + ": " + ec.message());
    }
    link_ = link;
  }
  spdlog::debug("pty: {} opened{}", slave_path_,
                link_.empty() ? std::string() : ", linked from " + link_.string());
}

PseudoTerminal::~PseudoTerminal() {
  if (!link_.empty()) {
    std::error_code ec;
    std::filesystem::remove(link_, ec);
  }
  if (slave_ >= 0) ::close(slave_);
  if (master_ >= 0) ::close(master_);
}

}  // namespace armlab::hil
