#include "fuzz_support.hpp"

#include <google/protobuf/stubs/logging.h>

namespace armlab::fuzz {

void quiet_protobuf() {
  google::protobuf::SetLogHandler(
      [](google::protobuf::LogLevel, const char*, int, const std::string&) {});
}

}  // namespace armlab::fuzz
