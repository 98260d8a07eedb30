#include "armlab/common/endpoint.hpp"

#include <arpa/inet.h>

#include "armlab/common/error.hpp"

namespace armlab {

Endpoint parse_endpoint(const std::string& text, const std::string& option, bool allow_zero) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0)
    throw Error(option + " " + text + ": expected HOST:PORT");
  const std::string digits = text.substr(colon + 1);
  long port = -1;
  if (!digits.empty() && digits.size() <= 5 &&
      digits.find_first_not_of("0123456789") == std::string::npos) {
    port = std::stol(digits);
  }
  const long lowest = allow_zero ? 0 : 1;
  if (port < lowest || port > 65535) {
    throw Error(option + " " + text + ": port must be " + std::to_string(lowest) + "..65535");
  }
  return {text.substr(0, colon), static_cast<std::uint16_t>(port)};
}

bool is_loopback(const std::string& host) {
  if (host == "localhost" || host == "::1") return true;
  in_addr a{};
  return ::inet_pton(AF_INET, host.c_str(), &a) == 1 && (ntohl(a.s_addr) >> 24) == 127U;
}

}  // namespace armlab
