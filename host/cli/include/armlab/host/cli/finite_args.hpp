// The numeric command-line arguments of a subcommand that must be finite numbers. CLI11
// reads "nan", "inf" and "1e999" as doubles, and its Range checks let NaN through (every
// comparison with NaN is false), so each subcommand lists its numbers here and they are
// checked before it runs: "fk: joint 1 (waist) is nan, not a finite number".
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace armlab::host {

class FiniteArgs {
 public:
  // A single number, labelled as the user types it ("--effort").
  FiniteArgs& value(std::string label, const double& v);
  // A list, element i labelled labels[i] ("X", "Y", "Z"); elements past the labels are
  // "value N" (from 1).
  FiniteArgs& values(std::vector<std::string> labels, const std::vector<double>& v);
  // Arm joint angles in chain order, labelled "joint N (NAME)" with the names the check is
  // given (they come from the arm description, read only when a value is not finite).
  FiniteArgs& joints(const std::vector<double>& v);

  using JointNames = std::function<std::vector<std::string>()>;
  // Throws armlab::Error "COMMAND: LABEL is VALUE, not a finite number" for the first value
  // that is NaN or infinite, in the order they were listed.
  void check(const std::string& command, const JointNames& joint_names) const;

 private:
  struct Entry {
    std::vector<std::string> labels;  // one for value()
    const double* single = nullptr;
    const std::vector<double>* list = nullptr;
    bool joints = false;
  };
  std::vector<Entry> entries_;
};

// Throws armlab::Error "COMMAND: LABEL is VALUE, not a finite number" unless `v` is finite.
void require_finite(const std::string& command, const std::string& label, double v);

}  // namespace armlab::host
