#include "armlab/common/yaml_reader.hpp"

#include <cstddef>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace armlab {

namespace {

// More nodes than any configuration has. An alias is walked again at each use, so a small
// file of aliases of aliases can stand for billions of nodes; the walk stops here.
constexpr std::size_t kMaxNodes = 100000;

}  // namespace

void refuse_repeated_keys(const YAML::Node& root, const std::string& source_name) {
  // Depth first over an explicit stack: a deeply nested input must not exhaust the call stack.
  std::vector<YAML::Node> todo;
  std::size_t seen = 0;
  const auto visit = [&](const YAML::Node& n) {
    if (++seen > kMaxNodes) {
      throw ConfigError(source_name + ": more than " + std::to_string(kMaxNodes) +
                        " YAML nodes (each use of an alias counted), more than a configuration "
                        "has");
    }
    todo.push_back(n);
  };
  visit(root);
  while (!todo.empty()) {
    const YAML::Node n = std::move(todo.back());
    todo.pop_back();
    if (n.IsMap()) {
      std::set<std::string> keys;
      for (const auto& entry : n) {
        if (entry.first.IsScalar() && !keys.insert(entry.first.Scalar()).second) {
          throw ConfigError(source_name + ": line " + std::to_string(entry.first.Mark().line + 1) +
                            ": '" + valid_utf8(entry.first.Scalar()) +
                            "' appears twice in one mapping (YAML keys are unique)");
        }
        visit(entry.second);
      }
    } else if (n.IsSequence()) {
      for (const auto& item : n) visit(item);
    }
  }
}

}  // namespace armlab
