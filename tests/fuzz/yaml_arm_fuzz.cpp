// The arm description's loader (common/src/arm_config.cpp, config/rx200.yaml). The names it
// accepts go out in every state message, so they must be valid UTF-8.
#include <string_view>

#include "armlab/common/text.hpp"
#include "yaml_loader.hpp"

namespace {

void check_name(const std::string& name) {
  ARMLAB_FUZZ_CHECK(armlab::invalid_utf8_at(name) == std::string_view::npos,
                    "an accepted name is not valid UTF-8: %s", armlab::fuzz::escaped(name).c_str());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return armlab::fuzz::run_loader(data, size, [](const std::string& text) {
    const armlab::ArmConfig c = armlab::parse_arm_config(text, "fuzz.yaml");
    check_name(c.name);
    for (const armlab::ServoConfig& s : c.servos) {
      check_name(s.name);
      check_name(s.joint);
    }
    for (const armlab::JointConfig& j : c.joints) check_name(j.name);
  });
}
