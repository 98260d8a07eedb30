// The station's request rules (rules.hpp).
#include "rules.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>

#include "armlab/common/endpoint.hpp"

namespace armlab::host::station {

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

}  // namespace

std::string host_name(std::string_view authority) {
  if (authority.starts_with('[')) {
    const std::size_t end = authority.find(']');
    return lower(authority.substr(1, end == std::string_view::npos ? end : end - 1));
  }
  const std::size_t colon = authority.find(':');
  // More than one colon: an IPv6 literal without brackets (no port then).
  if (colon != std::string_view::npos && authority.find(':', colon + 1) == std::string_view::npos)
    authority = authority.substr(0, colon);
  std::string h = lower(authority);
  if (h.ends_with('.')) h.pop_back();  // "localhost." is localhost
  return h;
}

bool host_allowed(std::string_view host_header, const std::string& listen_host,
                  const std::string& local_addr, const std::vector<std::string>& extra) {
  const std::string h = host_name(host_header);
  if (h.empty()) return false;
  // A wildcard listen address is no name of the station's ("0.0.0.0" reaches it from a
  // page in the browser on this machine): the address the client reached counts instead.
  const std::string listen = host_name(listen_host);
  const bool wildcard = listen == "0.0.0.0" || listen == "::" || listen.empty();
  if (is_loopback(h) || (!wildcard && h == listen) || h == host_name(local_addr)) return true;
  return std::any_of(extra.begin(), extra.end(),
                     [&](const std::string& e) { return h == host_name(e); });
}

bool same_origin(std::string_view origin, std::string_view host_header) {
  if (origin.empty()) return true;  // not a browser's cross-site request: they send one
  constexpr std::string_view kScheme = "http://";
  return origin.starts_with(kScheme) && !host_header.empty() &&
         lower(origin.substr(kScheme.size())) == lower(host_header);
}

bool is_json_type(std::string_view content_type) {
  const std::string t = lower(content_type.substr(0, content_type.find(';')));
  const std::size_t a = t.find_first_not_of(" \t");
  const std::size_t b = t.find_last_not_of(" \t");
  return a != std::string::npos && t.substr(a, b - a + 1) == "application/json";
}

int json_depth(std::string_view text, int limit) {
  int depth = 0;
  int deepest = 0;
  bool in_string = false;
  bool escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
      if (deepest > limit) return deepest;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

std::string quote(std::string_view s) {
  std::string out = "'";
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\'' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20 || u == 0x7F) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "'";
}

}  // namespace armlab::host::station
