// The twin's scene files (hil/src/scene.cpp, config/scenes/), and the world loading what
// parses (blocks on the board, no overlaps).
#include "armlab/hil/scene.hpp"
#include "armlab/hil/world.hpp"
#include "yaml_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return armlab::fuzz::run_loader(data, size, [](const std::string& text) {
    static const armlab::workspace::Board board =
        armlab::workspace::load_board(armlab::workspace::default_board_path());
    auto blocks = armlab::hil::parse_scene(text, "fuzz.yaml");
    armlab::hil::World world(armlab::fuzz::arm(), board);
    try {
      world.load(std::move(blocks));
    } catch (const armlab::Error&) {
      // The world's refusals name the block, not the file.
    }
  });
}
