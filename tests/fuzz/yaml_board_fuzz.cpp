// The board's loader (common/src/workspace.cpp, config/board.yaml).
#include "armlab/common/workspace.hpp"
#include "yaml_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return armlab::fuzz::run_loader(data, size, [](const std::string& text) {
    (void)armlab::workspace::parse_board(text, "fuzz.yaml");
  });
}
