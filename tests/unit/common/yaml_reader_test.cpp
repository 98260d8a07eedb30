// parse_yaml and refuse_repeated_keys (common/yaml_reader.hpp): what every loader's YAML
// passes before its fields are read.
#include "armlab/common/yaml_reader.hpp"

#include <gtest/gtest.h>

#include <string>

#include "armlab/common/error.hpp"

namespace armlab {
namespace {

// The refusal's message, or "" when the text is taken.
std::string error_of(const std::string& text) {
  try {
    (void)parse_yaml(text, "f.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ParseYaml, AKeyThatRepeatsInOneMappingIsRefusedWithItsLine) {
  EXPECT_EQ(error_of("a: 1\nb: {c: 2, d: 3}\nlist: [{c: 1}, {c: 2}]\n"), "");
  EXPECT_EQ(error_of("a: 1\nb: 2\na: 3\n"),
            "f.yaml: line 3: 'a' appears twice in one mapping (YAML keys are unique)");
  // Deep inside a list of mappings
  EXPECT_EQ(error_of("joints:\n  - {name: waist, lower: -3}\n  - {name: elbow, name: wrist}\n"),
            "f.yaml: line 3: 'name' appears twice in one mapping (YAML keys are unique)");
  // Quoted with its bytes outside UTF-8 written in hex
  EXPECT_EQ(error_of("x\xF4: 1\nx\xF4: 2\n"),
            "f.yaml: line 2: 'x\\xF4' appears twice in one mapping (YAML keys are unique)");
}

TEST(ParseYaml, AliasesOfAliasesThatStandForMillionsOfNodesAreRefused) {
  // Ten levels of ten aliases each: 10^10 nodes when walked, 1 KB of text.
  std::string text = "l0: &l0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i <= 10; ++i) {
    const std::string prev = "*l" + std::to_string(i - 1);
    text += "l" + std::to_string(i) + ": &l" + std::to_string(i) + " [";
    for (int k = 0; k < 10; ++k) text += (k > 0 ? ", " : "") + prev;
    text += "]\n";
  }
  EXPECT_EQ(error_of(text),
            "f.yaml: more than 100000 YAML nodes (each use of an alias counted), more than a "
            "configuration has");
  // A few aliases are fine
  EXPECT_EQ(error_of("base: &b {hue: 1}\nred: *b\nblue: *b\n"), "");
}

TEST(ParseYaml, NotYamlIsNamedAsSuch) {
  const std::string m = error_of("a: [1, 2\n");
  EXPECT_EQ(m.rfind("f.yaml: not valid YAML: ", 0), 0u) << m;
}

}  // namespace
}  // namespace armlab
