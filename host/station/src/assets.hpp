// The page's files, built into the binary (cmake/embed_assets.cmake writes assets.cpp from
// host/station/web and the npm packages it uses): nothing is fetched from elsewhere when it runs.
#pragma once
#include <string_view>
#include <vector>

namespace armlab::host::station {

struct Asset {
  std::string_view path;  // "/station.js"
  std::string_view type;  // "text/javascript"
  std::string_view body;
};

[[nodiscard]] const std::vector<Asset>& assets();

}  // namespace armlab::host::station
