// Knobs of the seeded random tests from the environment.
#pragma once

#include <cstdint>
#include <cstdlib>

namespace armlab::test {

// A count or seed from the environment (ARMLAB_RANDOM_CASES, ARMLAB_RANDOM_SEED), or the default.
inline std::uint32_t env_or(const char* name, std::uint32_t fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? static_cast<std::uint32_t>(std::strtoul(v, nullptr, 0))
                                    : fallback;
}

}  // namespace armlab::test
