// Where the programs find the project's configuration files (rx200.yaml, board.yaml,
// camera.yaml, vision.yaml, scenes/).
#pragma once

#include <filesystem>

namespace armlab {

// $ARMLAB_CONFIG_DIR when set; else the source tree's config/ the programs were built from,
// when it is there; else the installed copy beside the executable,
// <prefix>/bin/../share/armlab/config (the armlab-host package); else the source tree's path.
[[nodiscard]] std::filesystem::path config_dir();

}  // namespace armlab
