// A recorded folder's frame JSON (host/src/vision/frame_source.cpp, written by armlab-hil
// --record): refused with a ConfigError naming the file, or read into numbers the frame can
// hold.
#include "armlab/host/vision/frame_source.hpp"
#include "yaml_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return armlab::fuzz::run_loader(data, size, [](const std::string& text) {
    (void)armlab::host::vision::parse_recorded_frame(text, "fuzz.yaml", 7);
  });
}
