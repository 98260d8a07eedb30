// Teach and repeat.
//
// Teach: a TeachRecorder turns the torque off and records, on request, the arm's measured
// joint angles as waypoints and the gripper events between them, in order, then saves them
// (motion/teach_file.hpp). Who asks (standard input's lines, the station's buttons) is the
// caller's business; the recorder is not thread-safe (the station holds its lock around it).
//
// Repeat: plays a recording `cycles` times with torque on, each waypoint a time-optimal
// joint move (move.hpp) and each gripper event followed by the fingers' travel, waited on
// the host clock. It stops at the first move that does not succeed (the result says which)
// and, through Hooks, at the operator's stop.
#pragma once

#include <chrono>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/host/clients/controller_client.hpp"
#include "armlab/host/motion/teach_file.hpp"
#include "armlab/host/ops/hooks.hpp"
#include "armlab/host/ops/move.hpp"

namespace armlab::host::ops {

// A gripper event's travel before the repeat goes on.
constexpr std::chrono::milliseconds kGripperTravel{600};

class TeachRecorder {
 public:
  TeachRecorder(ControllerClient& client, const ArmConfig& config)
      : client_(client), config_(config) {}

  // Torque off and the recording cleared: the arm can be moved by hand.
  void start();
  // Records the arm's measured joint angles [rad] and returns the step. Before start() it
  // is refused (Error saying to start teaching first): a waypoint of an arm held by its
  // motors is not one taught by hand.
  const TeachStep& waypoint();
  // Records a gripper event (kOpen or kClose; a waypoint is refused with Error); likewise
  // only after start().
  void gripper(TeachStep::Kind kind);
  // Writes the recording; throws Error naming `path` when nothing is recorded yet.
  void save(const std::string& path) const;

  [[nodiscard]] const std::vector<TeachStep>& steps() const noexcept { return steps_; }
  [[nodiscard]] std::size_t waypoints() const noexcept;
  // Whether start() was called: teaching, the recording open for steps.
  [[nodiscard]] bool started() const noexcept { return started_; }

 private:
  void check_started(const char* what) const;

  ControllerClient& client_;
  const ArmConfig& config_;
  std::vector<TeachStep> steps_;
  bool started_ = false;
};

// [{waypoint: [rad...]} | {gripper: "open" | "close"}, ...]
[[nodiscard]] nlohmann::json steps_json(const std::vector<TeachStep>& steps);
// Whether `name` may name a recording in a folder: 1 to 64 letters, digits, _ or -.
[[nodiscard]] bool plain_name(const std::string& name) noexcept;

struct RepeatResult {
  int cycles = 0;                 // asked for
  int cycles_done = 0;            // completed
  std::vector<MoveResult> moves;  // in order, the failing one last
  int gripper_events = 0;
  bool succeeded = false;
  std::string reason;  // when not: "cycle 1, waypoint 2: ABORTED (...)"
  double elapsed = 0;  // [s] host-clock time the repeat took
};

// Throws Error when `steps` is empty, Cancelled when stopped.
RepeatResult repeat(ControllerClient& c, const ArmConfig& config,
                    const std::vector<TeachStep>& steps, int cycles, const Hooks& hooks = {});

// {ok, cycles, cycles_done, moves (the count), gripper_events, elapsed_s, reason, trajectory:
//  [each move's to_json]}
[[nodiscard]] nlohmann::json to_json(const RepeatResult& r);

}  // namespace armlab::host::ops
