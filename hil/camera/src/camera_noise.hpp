// The twin camera's counter-based randomness (private to hil/src): a 64-bit hash of a counter
// instead of a seeded generator, so that frame k's noise and the checkerboard's poses are
// pure functions of (seed, k, pixel) and the same bits on every platform (the std::
// distributions are not specified bit for bit).
#pragma once

#include <array>
#include <cstdint>

namespace armlab::hil {

constexpr std::uint64_t mix64(std::uint64_t z) noexcept {  // splitmix64's finaliser
  z += 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// Uniform in [0, 1) from a counter: draw `index` of stream `stream` under `seed`.
inline double unit_draw(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) noexcept {
  const std::uint64_t z = mix64(mix64(seed) ^ mix64(stream * 0xD1B54A32D192ED03ULL + index));
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

// 4096 equiprobable standard-normal quantiles (unit variance), indexed by 12 random bits.
[[nodiscard]] const std::array<float, 4096>& gaussian_table();

// The hash key of frame `frame_index`'s noise; pixel i's 64 random bits are
// mix64(key + i * 0x9E3779B97F4A7C15): bits 0..35 the colour's three 12-bit Gaussians,
// 36..51 the depth's dropout, 52..63 its Gaussian.
[[nodiscard]] constexpr std::uint64_t frame_key(std::uint64_t seed,
                                                std::uint64_t frame_index) noexcept {
  return mix64(mix64(seed) ^ (frame_index * 0xD1B54A32D192ED03ULL));
}
[[nodiscard]] constexpr std::uint64_t pixel_bits(std::uint64_t key, std::size_t i) noexcept {
  return mix64(key + i * 0x9E3779B97F4A7C15ULL);
}

}  // namespace armlab::hil
