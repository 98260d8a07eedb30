#include "armlab/common/config_dir.hpp"

#include <cstdlib>
#include <system_error>

#ifndef ARMLAB_CONFIG_DIR
#define ARMLAB_CONFIG_DIR "config"
#endif

namespace armlab {

std::filesystem::path config_dir() {
  if (const char* env = std::getenv("ARMLAB_CONFIG_DIR"); env != nullptr && *env != '\0')
    return env;
  const std::filesystem::path built(ARMLAB_CONFIG_DIR);
  std::error_code ec;
  if (std::filesystem::is_directory(built, ec)) return built;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path installed = exe.parent_path().parent_path() / "share/armlab/config";
    if (std::filesystem::is_directory(installed, ec)) return installed;
  }
  return built;
}

}  // namespace armlab
