// The YAML map of a camera's intrinsics, shared by save_calibration / load_calibration
// (calibration.cpp) and save_intrinsics / load_intrinsics (intrinsics.cpp):
//   {width, height, fx, fy, cx, cy, distortion: [k1, k2, p1, p2, k3]}
// distortion is optional on reading (all zero). Implemented in intrinsics.cpp.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>

#include "armlab/host/vision/frame_source.hpp"

namespace armlab::host::vision::detail {

// Emits the map (after a YAML::Key ... YAML::Value, or as a document's value).
void emit_intrinsics(YAML::Emitter& e, const Intrinsics& intrinsics);
// `where` names the map, e.g. "FILE: calibration.intrinsics"; errors read "where.fx: missing".
// Throws ConfigError when the map or a field is missing or bad, or a size or focal length
// is not > 0.
[[nodiscard]] Intrinsics parse_intrinsics(const YAML::Node& node, const std::string& where);

}  // namespace armlab::host::vision::detail
