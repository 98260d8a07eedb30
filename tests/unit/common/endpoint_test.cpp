#include "armlab/common/endpoint.hpp"

#include <gtest/gtest.h>

#include "armlab/common/error.hpp"

namespace armlab {
namespace {

TEST(Endpoint, ParsesHostAndPort) {
  const Endpoint e = parse_endpoint("127.0.0.1:47600", "--listen", true);
  EXPECT_EQ(e.host, "127.0.0.1");
  EXPECT_EQ(e.port, 47600);
  EXPECT_EQ(parse_endpoint("127.0.0.1:0", "--listen", true).port, 0);
}

TEST(Endpoint, BadInputNamesTheOptionAndTheRule) {
  const auto message = [](const std::string& text, bool allow_zero) {
    try {
      (void)parse_endpoint(text, "--controller", allow_zero);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message("localhost", false), "--controller localhost: expected HOST:PORT");
  EXPECT_EQ(message("127.0.0.1:0", false), "--controller 127.0.0.1:0: port must be 1..65535");
  EXPECT_EQ(message("127.0.0.1:70000", true),
            "--controller 127.0.0.1:70000: port must be 0..65535");
  EXPECT_EQ(message("127.0.0.1:8x", true), "--controller 127.0.0.1:8x: port must be 0..65535");
  EXPECT_EQ(message(":80", true), "--controller :80: expected HOST:PORT");
}

}  // namespace
}  // namespace armlab
