// The controller's challenge-response authentication (common/auth.hpp) and the loopback rule.
#include "armlab/common/auth.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "armlab/common/endpoint.hpp"
#include "armlab/common/error.hpp"
#include "support/process.hpp"

namespace armlab::auth {
namespace {

std::string hex(const Digest& d) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (const unsigned char b : d) {
    out += digits[b >> 4];
    out += digits[b & 15];
  }
  return out;
}

TEST(Auth, HmacSha256MatchesRfc4231) {
  // RFC 4231, test case 2.
  EXPECT_EQ(hex(hmac_sha256("Jefe", "what do ya want for nothing?")),
            "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
}

TEST(Auth, AProofAnswersItsOwnNonceUnderItsOwnToken) {
  const std::string token = "0123456789abcdef0123";
  const std::string a = make_nonce();
  const std::string b = make_nonce();
  ASSERT_EQ(a.size(), kNonceBytes);
  EXPECT_NE(a, b);
  const std::string proof = prove(token, a);
  ASSERT_EQ(proof.size(), kProofBytes);
  EXPECT_TRUE(verify(token, a, proof));
  EXPECT_FALSE(verify(token, b, proof)) << "replayed on another nonce";
  EXPECT_FALSE(verify("0123456789abcdef0124", a, proof)) << "another token";
  EXPECT_FALSE(verify(token, a, proof.substr(0, 31))) << "truncated";
  std::string flipped = proof;
  flipped[5] = static_cast<char>(flipped[5] ^ 1);
  EXPECT_FALSE(verify(token, a, flipped));
}

TEST(Auth, TokenFilesAreReadAndCheckedNamingTheRule) {
  test::TempDir dir;
  const std::string good = dir.path() + "/good";
  std::ofstream(good) << "  9f2c4e1a7b3d5f608e1c  \nsecond line\n";
  EXPECT_EQ(read_token_file(good, "--token-file"), "9f2c4e1a7b3d5f608e1c");
  const std::string short_file = dir.path() + "/short";
  std::ofstream(short_file) << "abc\n";
  try {
    (void)read_token_file(short_file, "--token-file");
    FAIL() << "a short token was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "--token-file " + short_file +
                                         ": the token is 3 characters long, at least 16 are "
                                         "needed (e.g. openssl rand -hex 32)");
  }
  EXPECT_THROW((void)read_token_file(dir.path() + "/missing", "--token-file"), ConfigError);
}

TEST(Endpoint, LoopbackIsTheLoopbackNetOnly) {
  for (const char* h : {"127.0.0.1", "127.1.2.3", "localhost", "::1"})
    EXPECT_TRUE(is_loopback(h)) << h;
  for (const char* h : {"0.0.0.0", "192.168.1.20", "::", "robot", "127.0.0.1.example.org", ""})
    EXPECT_FALSE(is_loopback(h)) << h;
}

}  // namespace
}  // namespace armlab::auth
