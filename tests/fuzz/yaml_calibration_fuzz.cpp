// The extrinsic calibration's loader (host/src/vision/calibration.cpp).
#include "armlab/host/vision/calibration.hpp"
#include "yaml_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return armlab::fuzz::run_loader(data, size, [](const std::string& text) {
    (void)armlab::host::vision::parse_calibration(text, "fuzz.yaml");
  });
}
