#include "armlab/common/auth.hpp"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <openssl/rand.h>

#include <fstream>

#include "armlab/common/error.hpp"

namespace armlab::auth {

std::string make_nonce() {
  std::string nonce(kNonceBytes, '\0');
  if (RAND_bytes(reinterpret_cast<unsigned char*>(nonce.data()), static_cast<int>(nonce.size())) !=
      1) {
    throw Error("authentication: the random generator (OpenSSL RAND_bytes) failed");
  }
  return nonce;
}

Digest hmac_sha256(std::string_view key, std::string_view data) {
  Digest out{};
  unsigned int length = 0;
  const unsigned char* ok =
      HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()),
           reinterpret_cast<const unsigned char*>(data.data()), data.size(), out.data(), &length);
  if (ok == nullptr || length != out.size())
    throw Error("authentication: HMAC-SHA256 (OpenSSL) failed");
  return out;
}

std::string prove(std::string_view token, std::string_view nonce) {
  std::string message(kProofContext);
  message.append(nonce);
  const Digest d = hmac_sha256(token, message);
  return {reinterpret_cast<const char*>(d.data()), d.size()};
}

bool verify(std::string_view token, std::string_view nonce, std::string_view proof) {
  if (proof.size() != kProofBytes) return false;
  const std::string expected = prove(token, nonce);
  return CRYPTO_memcmp(expected.data(), proof.data(), kProofBytes) == 0;
}

std::string read_token_file(const std::string& path, const std::string& option) {
  std::ifstream in(path);
  if (!in) throw ConfigError(option + " " + path + ": cannot read the token file");
  std::string line;
  std::getline(in, line);
  const char* space = " \t\r\n";
  const auto first = line.find_first_not_of(space);
  const std::string token = first == std::string::npos
                                ? ""
                                : line.substr(first, line.find_last_not_of(space) - first + 1);
  if (token.size() < kMinTokenBytes) {
    throw ConfigError(option + " " + path + ": the token is " + std::to_string(token.size()) +
                      " characters long, at least " + std::to_string(kMinTokenBytes) +
                      " are needed (e.g. openssl rand -hex 32)");
  }
  return token;
}

}  // namespace armlab::auth
