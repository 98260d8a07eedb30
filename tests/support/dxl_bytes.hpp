// Byte helpers shared by the Dynamixel codec tests: hex in and out, a comparison that
// prints both packets and where they differ, and encoder output as a vector.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>
#include <iomanip>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "armlab/dxl/crc.hpp"
#include "armlab/dxl/parser.hpp"
#include "armlab/dxl/protocol.hpp"
#include "support/env.hpp"

namespace armlab::dxl::test {

using Bytes = std::vector<std::uint8_t>;

inline Bytes from_hex(std::string_view text) {
  Bytes out;
  int nibbles = 0;
  unsigned value = 0;
  for (const char c : text) {
    unsigned digit = 0;
    if (c >= '0' && c <= '9') {
      digit = static_cast<unsigned>(c - '0');
    } else if (c >= 'A' && c <= 'F') {
      digit = static_cast<unsigned>(c - 'A' + 10);
    } else if (c >= 'a' && c <= 'f') {
      digit = static_cast<unsigned>(c - 'a' + 10);
    } else {
      continue;
    }
    value = value * 16 + digit;
    if (++nibbles == 2) {
      out.push_back(static_cast<std::uint8_t>(value));
      nibbles = 0;
      value = 0;
    }
  }
  return out;
}

inline std::string hex(std::span<const std::uint8_t> bytes) {
  std::ostringstream s;
  s << std::hex << std::uppercase << std::setfill('0');
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    if (i > 0) s << ' ';
    s << std::setw(2) << static_cast<unsigned>(bytes[i]);
  }
  return s.str();
}

inline testing::AssertionResult same_bytes(std::span<const std::uint8_t> expected,
                                           std::span<const std::uint8_t> actual) {
  if (std::equal(expected.begin(), expected.end(), actual.begin(), actual.end())) {
    return testing::AssertionSuccess();
  }
  std::size_t first = 0;
  while (first < expected.size() && first < actual.size() && expected[first] == actual[first]) {
    ++first;
  }
  return testing::AssertionFailure()
         << "\n  expected (" << expected.size() << " bytes): " << hex(expected) << "\n  actual   ("
         << actual.size() << " bytes): " << hex(actual) << "\n  first difference at byte " << first;
}

template <typename Encode>
Bytes encoded(Encode&& encode) {
  std::array<std::uint8_t, kMaxPacketSize> buffer{};
  const std::size_t n = encode(std::span<std::uint8_t>(buffer));
  return Bytes(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(n));
}

// Appends a CRC to hand-made packet bytes (header through last parameter).
inline Bytes with_crc(Bytes bytes) {
  const std::uint16_t crc = crc16(bytes);
  bytes.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  bytes.push_back(static_cast<std::uint8_t>(crc >> 8));
  return bytes;
}

// A parsed packet copied out of the parser.
struct Parsed {
  std::uint8_t id = 0;
  std::uint8_t instruction = 0;
  std::uint8_t error = 0;
  Bytes params;
  Bytes raw;

  bool operator==(const Parsed&) const = default;
};

inline Parsed copy_of(const Packet& p) {
  return {p.id, p.instruction, p.error, Bytes(p.params.begin(), p.params.end()),
          Bytes(p.raw.begin(), p.raw.end())};
}

using armlab::test::env_or;

// Every packet the parser finds in `bytes`, copied.
inline std::vector<Parsed> parse_all(StreamParser& parser, std::span<const std::uint8_t> bytes) {
  std::vector<Parsed> out;
  parser.feed(bytes, [&](const Packet& p) { out.push_back(copy_of(p)); });
  return out;
}

}  // namespace armlab::dxl::test
