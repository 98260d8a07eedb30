// calibrate-colours (colour_command.cpp adds it and its options) in the registry.
#include <memory>

#include "colour_command.hpp"
#include "registry.hpp"

namespace armlab::host::cli {

void register_colour_command(Registry& r) {
  const GlobalOptions& g = r.globals();
  auto args = std::make_shared<ColourArgs>();
  r.adopt(add_calibrate_colours(r.app(), *args),
          [args, &g] { return run_calibrate_colours(*args, g.json); });
}

}  // namespace armlab::host::cli
