// Typed field reads out of a YAML tree that name the file, the field path and the value in
// every error (ConfigError), e.g. "board.yaml: tags[2].size: 'big' is not a number".
// Shared by the loaders of the arm description, the board and the scenes.
#pragma once

#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "armlab/common/error.hpp"
#include "armlab/common/text.hpp"

namespace armlab {

// Reads typed fields out of a YAML tree, naming the field path in every error.
class YamlReader {
 public:
  explicit YamlReader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw ConfigError(source_ + ": " + path + ": " + what);
  }

  YAML::Node child(const YAML::Node& node, const std::string& path, const std::string& key) const {
    if (!node.IsMap()) fail(path, "expected a mapping");
    YAML::Node c = node[key];
    if (!c) fail(join(path, key), "missing field");
    return c;
  }

  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

  // A node quoted for an error message; bytes outside valid UTF-8 written as \xNN.
  std::string text(const YAML::Node& n) const {
    if (n.IsScalar()) return "'" + valid_utf8(n.Scalar()) + "'";
    std::ostringstream s;
    s << n;
    return valid_utf8(s.str());
  }

  double number(const YAML::Node& node, const std::string& path, const std::string& key) const {
    const YAML::Node n = child(node, path, key);
    double v = 0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(join(path, key), text(n) + " is not a number");
    }
    if (!std::isfinite(v)) fail(join(path, key), text(n) + " is not a finite number");
    return v;
  }

  long long integer(const YAML::Node& node, const std::string& path, const std::string& key,
                    long long min, long long max) const {
    const YAML::Node n = child(node, path, key);
    long long v = 0;
    try {
      v = n.as<long long>();
    } catch (const YAML::Exception&) {
      fail(join(path, key), text(n) + " is not an integer");
    }
    if (v < min || v > max) {
      fail(join(path, key),
           std::to_string(v) + " is outside " + std::to_string(min) + ".." + std::to_string(max));
    }
    return v;
  }

  std::string string(const YAML::Node& node, const std::string& path,
                     const std::string& key) const {
    const YAML::Node n = child(node, path, key);
    if (!n.IsScalar() || n.Scalar().empty()) fail(join(path, key), "expected a non-empty string");
    // Names travel on in protobuf strings and JSON, where only valid UTF-8 parses.
    if (const std::size_t at = invalid_utf8_at(n.Scalar()); at != std::string_view::npos) {
      fail(join(path, key),
           text(n) + " is not valid UTF-8 (byte " + std::to_string(at) + " of the string)");
    }
    return n.Scalar();
  }

  YAML::Node sequence(const YAML::Node& node, const std::string& path,
                      const std::string& key) const {
    const YAML::Node n = child(node, path, key);
    if (!n.IsSequence()) fail(join(path, key), "expected a list, got " + text(n));
    return n;
  }

  std::vector<double> numbers(const YAML::Node& node, const std::string& path,
                              const std::string& key) const {
    const YAML::Node n = sequence(node, path, key);
    std::vector<double> out;
    for (std::size_t i = 0; i < n.size(); ++i) {
      const std::string p = join(path, key) + "[" + std::to_string(i) + "]";
      double v = 0;
      try {
        v = n[i].as<double>();
      } catch (const YAML::Exception&) {
        fail(p, text(n[i]) + " is not a number");
      }
      if (!std::isfinite(v)) fail(p, text(n[i]) + " is not a finite number");
      out.push_back(v);
    }
    return out;
  }

  std::array<double, 3> vec3(const YAML::Node& node, const std::string& path,
                             const std::string& key) const {
    const std::vector<double> v = numbers(node, path, key);
    if (v.size() != 3) fail(join(path, key), "expected 3 numbers, got " + std::to_string(v.size()));
    return {v[0], v[1], v[2]};
  }

  // Optional fields: the default when the key is absent, the same checks when present.
  static bool has(const YAML::Node& node, const std::string& key) {
    return node.IsMap() && static_cast<bool>(node[key]);
  }
  double number_or(const YAML::Node& node, const std::string& path, const std::string& key,
                   double fallback) const {
    return has(node, key) ? number(node, path, key) : fallback;
  }
  // A number inside [min, max].
  double number_in(const YAML::Node& node, const std::string& path, const std::string& key,
                   double min, double max) const {
    const double v = number(node, path, key);
    if (v < min || v > max) {
      std::ostringstream s;
      s << v << " is outside " << min << ".." << max;
      fail(join(path, key), s.str());
    }
    return v;
  }
  // Exactly two numbers, the first below the second (an interval).
  std::array<double, 2> interval(const YAML::Node& node, const std::string& path,
                                 const std::string& key) const {
    const std::vector<double> v = numbers(node, path, key);
    if (v.size() != 2) fail(join(path, key), "expected [min, max], got " + text(node[key]));
    if (!(v[0] < v[1])) fail(join(path, key), "min " + text(node[key]) + " must be below max");
    return {v[0], v[1]};
  }
  // An 8-bit colour [b, g, r]: three integers 0..255.
  std::array<std::uint8_t, 3> bgr(const YAML::Node& node, const std::string& path,
                                  const std::string& key) const {
    const std::vector<double> v = numbers(node, path, key);
    if (v.size() != 3) fail(join(path, key), "expected [b, g, r]");
    std::array<std::uint8_t, 3> out{};
    for (std::size_t i = 0; i < 3; ++i) {
      if (!(v[i] >= 0 && v[i] <= 255) || std::floor(v[i]) != v[i]) {
        std::ostringstream s;
        s << "channel " << v[i] << " is not an integer 0..255";
        fail(join(path, key), s.str());
      }
      out[i] = static_cast<std::uint8_t>(v[i]);
    }
    return out;
  }

 private:
  std::string source_;
};

// The text of a configuration file; ConfigError "PATH: cannot open the WHAT" when unreadable.
inline std::string read_config_file(const std::filesystem::path& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path.string() + ": cannot open the " + what);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// ConfigError "SOURCE: line N: 'KEY' appears twice in one mapping" for the first key that
// repeats in any mapping of the tree. YAML forbids it, but yaml-cpp keeps both, and a lookup
// would take the first one silently.
void refuse_repeated_keys(const YAML::Node& root, const std::string& source_name);

// The YAML tree of `yaml_text`; ConfigError "SOURCE: not valid YAML: ..." when it does not
// parse, and refuse_repeated_keys' error when a key repeats.
inline YAML::Node parse_yaml(const std::string& yaml_text, const std::string& source_name) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    // yaml-cpp may quote the byte it stopped at, which alone need not be UTF-8.
    throw ConfigError(source_name + ": not valid YAML: " + valid_utf8(e.what()));
  }
  refuse_repeated_keys(root, source_name);
  return root;
}

}  // namespace armlab
