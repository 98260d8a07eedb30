// "HOST:PORT" addresses on the command lines of the programs.
#pragma once

#include <cstdint>
#include <string>

namespace armlab {

struct Endpoint {
  std::string host;
  std::uint16_t port = 0;
};

// Parses "HOST:PORT"; `option` names the option in the error ("--listen 127.0.0.1: port
// must be 0..65535"). Port 0 (pick a free one) only when `allow_zero`.
[[nodiscard]] Endpoint parse_endpoint(const std::string& text, const std::string& option,
                                      bool allow_zero);

// Whether `host` names this machine's loopback interface: 127.0.0.0/8, ::1 or localhost.
[[nodiscard]] bool is_loopback(const std::string& host);

}  // namespace armlab
