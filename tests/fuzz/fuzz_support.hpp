// What the fuzz targets share: an invariant check that prints the numbers and aborts (libFuzzer
// then keeps the input as a crash), and the project's own configuration, loaded once.
#pragma once

#include <cstdio>
#include <cstdlib>

#include "armlab/common/arm_config.hpp"

// ARMLAB_FUZZ_CHECK(a == b, "a %d b %d", a, b): the condition, then printf-style numbers.
#define ARMLAB_FUZZ_CHECK(condition, ...)                           \
  do {                                                              \
    if (!(condition)) {                                             \
      std::fprintf(stderr, "invariant violated: %s: ", #condition); \
      std::fprintf(stderr, __VA_ARGS__);                            \
      std::fputc('\n', stderr);                                     \
      std::abort();                                                 \
    }                                                               \
  } while (false)

namespace armlab::fuzz {

// Protobuf's complaints about the input (invalid UTF-8 in a string field) stay quiet; the
// targets check what the code makes of it.
void quiet_protobuf();

// config/rx200.yaml of the source tree.
inline const ArmConfig& arm() {
  static const ArmConfig config = load_arm_config(default_config_path());
  return config;
}

}  // namespace armlab::fuzz
