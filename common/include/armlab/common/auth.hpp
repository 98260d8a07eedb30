// Challenge-response authentication of armlab-controller's clients (proto/controller.proto,
// Challenge and Authenticate). The controller answers a session's Hello with a fresh random
// nonce; the client proves it holds the shared token by sending
// HMAC-SHA256(token, kProofContext || nonce). The token never crosses the wire, and a proof
// answers its own session's nonce only: one recorded and replayed on another session does
// not match. This authenticates the client; it does not encrypt or sign what follows (on
// an untrusted network, tunnel the connection: README, "On the real arm").
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>

namespace armlab::auth {

inline constexpr std::size_t kNonceBytes = 32;
inline constexpr std::size_t kProofBytes = 32;     // SHA-256
inline constexpr std::size_t kMinTokenBytes = 16;  // a token file's shortest accepted token
// What the proof's MAC covers before the nonce, so that it answers nothing but this protocol.
inline constexpr std::string_view kProofContext = "armlab.controller.v1 authenticate";

using Digest = std::array<unsigned char, kProofBytes>;

// kNonceBytes from OpenSSL's random generator; throws armlab::Error when it fails.
[[nodiscard]] std::string make_nonce();
// HMAC-SHA256 of `data` under `key` (RFC 2104).
[[nodiscard]] Digest hmac_sha256(std::string_view key, std::string_view data);
// The client's answer to `nonce`.
[[nodiscard]] std::string prove(std::string_view token, std::string_view nonce);
// Whether `proof` answers `nonce` under `token` (compared in constant time).
[[nodiscard]] bool verify(std::string_view token, std::string_view nonce, std::string_view proof);

// The token in file `path`: its first line, surrounding whitespace removed. Throws
// ConfigError naming `option`, the file and the rule: missing or unreadable, or a token
// shorter than kMinTokenBytes.
[[nodiscard]] std::string read_token_file(const std::string& path, const std::string& option);

}  // namespace armlab::auth
