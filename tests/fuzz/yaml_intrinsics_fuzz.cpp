// The intrinsic calibration's loader (host/vision/src/intrinsics.cpp).
#include "armlab/host/vision/intrinsics.hpp"
#include "yaml_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return armlab::fuzz::run_loader(data, size, [](const std::string& text) {
    (void)armlab::host::vision::parse_intrinsics_file(text, "fuzz.yaml");
  });
}
