// The body of each YAML loader's fuzz target: the input as a file's text, the loader run on
// it. Refusing is fine when it is an armlab::Error (ConfigError) with a message; any other
// exception escapes to libFuzzer, which reports it as a crash: a loader must name the file and
// the field, never let a YAML::Exception or std::exception out.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "armlab/common/error.hpp"
#include "fuzz_support.hpp"

namespace armlab::fuzz {

template <typename Loader>
int run_loader(const std::uint8_t* data, std::size_t size, Loader&& load) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    load(text);
  } catch (const armlab::Error& e) {
    ARMLAB_FUZZ_CHECK(std::string(e.what()).find("fuzz.yaml") != std::string::npos,
                      "refusal does not name the file: %s", e.what());
  }
  return 0;
}

}  // namespace armlab::fuzz
