// What the fuzz targets share: an invariant check that prints the numbers and aborts (libFuzzer
// then keeps the input as a crash), and the project's own configuration, loaded once.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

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

// Bytes as a C string literal's body (printable ASCII as it is, the rest as \ooo), for a
// finding's message.
inline std::string escaped(std::string_view bytes) {
  std::string out;
  for (const char c : bytes) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7f && u != '\\') {
      out += c;
    } else {
      char oct[5];
      std::snprintf(oct, sizeof oct, "\\%03o", u);
      out += oct;
    }
  }
  return out;
}

// config/rx200.yaml of the source tree.
inline const ArmConfig& arm() {
  static const ArmConfig config = load_arm_config(default_config_path());
  return config;
}

}  // namespace armlab::fuzz
