#include "armlab/host/cli/finite_args.hpp"

#include <cmath>

#include "armlab/common/error.hpp"

namespace armlab::host {

namespace {

std::string spelled(double v) {
  if (std::isnan(v)) return "nan";
  return v > 0 ? "inf" : "-inf";
}

std::string element_label(const std::vector<std::string>& labels, std::size_t i) {
  return i < labels.size() ? labels[i] : "value " + std::to_string(i + 1);
}

}  // namespace

void require_finite(const std::string& command, const std::string& label, double v) {
  if (!std::isfinite(v))
    throw Error(command + ": " + label + " is " + spelled(v) + ", not a finite number");
}

FiniteArgs& FiniteArgs::value(std::string label, const double& v) {
  entries_.push_back({{std::move(label)}, &v, nullptr, false});
  return *this;
}

FiniteArgs& FiniteArgs::values(std::vector<std::string> labels, const std::vector<double>& v) {
  entries_.push_back({std::move(labels), nullptr, &v, false});
  return *this;
}

FiniteArgs& FiniteArgs::joints(const std::vector<double>& v) {
  entries_.push_back({{}, nullptr, &v, true});
  return *this;
}

void FiniteArgs::check(const std::string& command, const JointNames& joint_names) const {
  for (const Entry& e : entries_) {
    if (e.single != nullptr) require_finite(command, e.labels.front(), *e.single);
    if (e.list == nullptr) continue;
    for (std::size_t i = 0; i < e.list->size(); ++i) {
      const double v = (*e.list)[i];
      if (std::isfinite(v)) continue;
      std::string label = element_label(e.labels, i);
      if (e.joints) {
        const std::vector<std::string> names =
            joint_names ? joint_names() : std::vector<std::string>{};
        label = "joint " + std::to_string(i + 1) + (i < names.size() ? " (" + names[i] + ")" : "");
      }
      require_finite(command, label, v);
    }
  }
}

}  // namespace armlab::host
