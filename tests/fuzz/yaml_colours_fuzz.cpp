// The colour model's loader (host/vision/src/colour_model.cpp, config/vision.yaml).
#include "armlab/host/vision/colour_model.hpp"
#include "yaml_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return armlab::fuzz::run_loader(data, size, [](const std::string& text) {
    (void)armlab::host::vision::parse_colour_model(text, "fuzz.yaml");
  });
}
