// A recorded folder's frame JSON (recording::parse_frame_json, armlab/common/recording.hpp;
// written by armlab-hil --record, read by the host's recorded-folder source and
// calibrate-colours): refused with a ConfigError naming the file, or read into numbers the
// frame can hold.
#include "armlab/common/recording.hpp"
#include "yaml_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return armlab::fuzz::run_loader(data, size, [](const std::string& text) {
    (void)armlab::recording::parse_frame_json(text, "fuzz.yaml", 7);
  });
}
