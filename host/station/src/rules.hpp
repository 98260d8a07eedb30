// The station's rules for a request's headers and body, as pure functions (no httplib): which
// Host names it answers to, which Origin may change its state, which Content-Type a command
// takes, how deep a command's JSON may nest, and how a value is quoted in an error.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace armlab::host::station {

// The host part of a Host header or of an origin's authority, lower case, without the port
// or an IPv6 literal's brackets: "LocalHost:8080" -> "localhost", "[::1]:80" -> "::1".
[[nodiscard]] std::string host_name(std::string_view authority);

// Whether `host_header` names this station: a loopback name (localhost, 127.x.x.x, ::1), the
// listen address (unless a wildcard: 0.0.0.0, ::), the address the client connected to
// (`local_addr`), or one of `extra`.
[[nodiscard]] bool host_allowed(std::string_view host_header, const std::string& listen_host,
                                const std::string& local_addr,
                                const std::vector<std::string>& extra);

// Whether a state-changing request's Origin (empty: none sent) is this station's own page:
// "http://" followed by exactly the request's Host header.
[[nodiscard]] bool same_origin(std::string_view origin, std::string_view host_header);

// application/json, with or without parameters (charset=utf-8), in any case.
[[nodiscard]] bool is_json_type(std::string_view content_type);

// The deepest nesting of arrays and objects in `text`, counted outside strings (stops
// counting past `limit` + 1). Text that is not JSON gives some number; the parser then says.
[[nodiscard]] int json_depth(std::string_view text, int limit);

// `s` in single quotes, every character kept: ' and \ escaped with \, a NUL or another
// control character as \u00XX, so that a message quoting it is neither cut short nor garbled.
[[nodiscard]] std::string quote(std::string_view s);

}  // namespace armlab::host::station
