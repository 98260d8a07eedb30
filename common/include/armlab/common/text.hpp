// Text that leaves a process in a protobuf string field or in JSON must be valid UTF-8: a
// proto3 string with invalid UTF-8 serializes, but its receiver's parser refuses the whole
// message, and nlohmann::json's dump() throws on it. Messages that quote their input (a
// yaml-cpp error naming the byte it stopped at, a value read from a file) can carry such
// bytes.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace armlab {

// `text` with each byte that does not belong to a valid UTF-8 sequence (RFC 3629: no
// overlong forms, no surrogates, nothing above U+10FFFF) written as "\xNN"; valid
// sequences, ASCII control characters included, are kept as they are.
[[nodiscard]] std::string valid_utf8(std::string_view text);

// The offset of the first byte of `text` that does not belong to a valid UTF-8 sequence (the
// same rules), or std::string_view::npos when all of it is valid.
[[nodiscard]] std::size_t invalid_utf8_at(std::string_view text) noexcept;

}  // namespace armlab
