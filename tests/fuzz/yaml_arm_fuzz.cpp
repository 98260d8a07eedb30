// The arm description's loader (common/src/arm_config.cpp, config/rx200.yaml).
#include "yaml_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return armlab::fuzz::run_loader(data, size, [](const std::string& text) {
    (void)armlab::parse_arm_config(text, "fuzz.yaml");
  });
}
