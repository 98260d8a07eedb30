// Pick and place as sequences of planned steps (the course's "click to grab / drop"):
//
//   pick:   [lift to the safe height]  open  approach  descend  close  lift
//   place:  [lift to the safe height]  approach  descend  open  retreat
//
// approach: a joint move (jerk-limited, synchronised) to a point straight above the target,
//           approach_height above it and at least at safe_height, so transit between stacks
//           happens above them; the tool's height along the move is checked by FK;
// descend / lift / retreat: straight vertical lines of the tool point (CartesianPlanner,
//           IK at 1 mm steps), at the grasp's pitch and roll; a place may retreat level
//           toward the arm instead (PlaceTarget::back_out);
// open / close: the gripper, which the executor waits on until the fingers stop.
//
// Targets are in the world frame (metres, radians). A cube is taken at its top-face centre
// as vision reports it, the fingers closing across the faces nearest the block's yaw (the
// roll folded by the cube's quarter-turn symmetry into the smallest wrist motion). Blocks
// beyond the straight-down reach are taken with the nearest pitch that works, up to
// max_pitch_change toward horizontal. Not real-time code: plans allocate and errors throw
// armlab::Error naming the step and the reason.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/kinematics.hpp"
#include "armlab/host/clients/controller_client.hpp"
#include "armlab/host/motion/ik.hpp"
#include "armlab/host/motion/planner.hpp"

namespace armlab::host {

struct PickPlaceOptions {
  double approach_height = 0.06;  // [m] above the grasp point for approach and retreat
  double safe_height = 0.12;      // [m] world z the tool approaches from and transits at
  double grasp_depth = 0.5;  // the tool point this fraction of the block's height below its top
  double release_clearance = 0.003;  // [m] the block's bottom above its support when released
  double max_pitch_change = 1.0;     // [rad] from straight down, for far targets
  double transit_clearance = 0.02;   // [m] a joint move's tool may dip this far under its ends
};

struct PickTarget {
  Eigen::Vector3d top_centre = Eigen::Vector3d::Zero();  // [m] world, the top face's centre
  double yaw = 0;                                        // [rad] world, of a block face
  double size = 0.025;                                   // [m] cube edge
  // The pads close across the faces at `yaw` as given (true: either pair of faces, whichever
  // moves the wrist least). False where only that pair has room for the open pads.
  bool either_pair = true;
};

// A column standing on the board that the arm must not sweep through (to the sky's tower):
// its footprint's centre and half width [m] (at any yaw: a cube's half diagonal) and its top.
struct KeepOut {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
  double half = 0;
  double top = 0;
};

struct PlaceTarget {
  Eigen::Vector3d surface =
      Eigen::Vector3d::Zero();  // [m] world: where the bottom face's centre goes
  double yaw = 0;               // [rad] world
  bool either_pair = true;      // as PickTarget's
  // The yaw left free (`yaw` ignored): the pads close level, across the arm's reach, so that
  // on a tilted place opening them dips neither finger into what the block is set on (a
  // rolled wrist at a side place swings the lower finger down through the stack's top).
  bool level_pads = false;
  // [rad] Placed at exactly this grasp pitch (to the sky: the one its reach analysis found
  // clear of the stack, reach.hpp); none: straight down if it can, else the nearest that works.
  std::optional<double> pitch;
  // [m] After opening, pull back this far level toward the arm's axis instead of rising
  // straight up: the open pads of a tilted place hang beside the block they let go of, and
  // rising leaves them there, where the arm's next move sweeps them down through the stack.
  double back_out = 0;
  // With back_out, the approach comes the same way (to back_out inward of the point above,
  // then level out over it). The approach's joint moves keep the arm, the fingers and the
  // held block clear of `keep_out`: when the direct move would sweep through it, the arm
  // takes the approach's shape where it points and then turns its waist alone; a place that
  // cannot is refused.
  std::optional<KeepOut> keep_out;
};

struct PlanStep {
  enum class Kind { kMove, kOpen, kClose };
  Kind kind = Kind::kMove;
  std::string label;       // "approach", "descend", ...
  TimedMove move;          // kMove only
  kin::JointAngles end{};  // [rad] the arm after the step
  // kOpen releasing a block: done once the pads stand this far apart [m] (the block's width
  // and room on either side), the fingers opening on through the next move; 0: done when
  // they stop.
  double release_opening = 0;
};

struct PickPlacePlan {
  std::vector<PlanStep> steps;
  double motion_time = 0;  // [s] the moves' durations summed (gripper waits not included)
  double pitch = 0;        // [rad] grasp pitch used (pi/2 = straight down)
  std::string note;        // e.g. the pitch was adjusted; often empty
  [[nodiscard]] kin::JointAngles end() const { return steps.back().end; }
};

class PickPlacePlanner {
 public:
  explicit PickPlacePlanner(const ArmConfig& config, PickPlaceOptions options = {});

  [[nodiscard]] PickPlacePlan pick(const kin::JointAngles& current, const PickTarget& block) const;
  // Places a held block of `size` [m], grasped as pick() grasps.
  [[nodiscard]] PickPlacePlan place(const kin::JointAngles& current, const PlaceTarget& where,
                                    double size) const;
  // Both, the place planned from where the pick ends.
  [[nodiscard]] PickPlacePlan pick_and_place(const kin::JointAngles& current,
                                             const PickTarget& block,
                                             const PlaceTarget& where) const;

  // Up to the safe height (when under it), then a joint move to `goal`: how the arm leaves
  // the board, e.g. to where the camera can see it all.
  [[nodiscard]] PickPlacePlan go_to(const kin::JointAngles& current, const kin::JointAngles& goal,
                                    const char* label) const;

  [[nodiscard]] const PickPlaceOptions& options() const noexcept { return options_; }

 private:
  // From `current` to straight above `grasp` (base frame), down to it, the gripper action,
  // and back up: appends the steps to `plan`. `pitch`/`roll` fixed by the caller.
  struct Sweep {  // what a visit's joint moves keep clear of, and what the gripper holds
    double back_out = 0;
    const KeepOut* keep_out = nullptr;
    double held = 0;  // [m] the held cube's edge (0: none)
  };
  void vertical_visit(kin::JointAngles& q, const Eigen::Vector3d& grasp, const IkTarget& shape,
                      PlanStep::Kind action, const char* down, const char* up, const Sweep& sweep,
                      PickPlacePlan& plan) const;
  // One way down to a grasp point that vertical_visit tries: the point, how far above it
  // the approach starts, and the IK targets there and at the point.
  struct Approach {
    Eigen::Vector3d grasp = Eigen::Vector3d::Zero();   // [m] world
    Eigen::Vector3d inward = Eigen::Vector3d::Zero();  // level unit vector toward the arm's axis
    Eigen::Isometry3d base_from_world = Eigen::Isometry3d::Identity();
    double rise = 0;     // [m] the point above, over the grasp point
    IkTarget above, at;  // base frame, at the pitch being tried
  };
  // vertical_visit's steps from the IK solution `start` above the grasp point: the approach
  // (or, with sweep.back_out, to inward of the point above and level out over it), down, the
  // gripper action, and up (or level back inward); throws armlab::Error when one fails.
  void visit_from(kin::JointAngles& q, const Approach& way, const IkSolution& start,
                  PlanStep::Kind action, const char* down, const char* up, const Sweep& sweep,
                  PickPlacePlan& plan) const;
  // Whether the straight joint path a -> b sweeps the arm (fingers at `held` / 2, and the
  // held cube) through the column.
  // The joint moves from `from` to `to` that keep clear of sweep.keep_out: the direct one,
  // or the shape of `to` at the waist angle of `from` and then the waist alone; throws
  // when neither does.
  [[nodiscard]] std::vector<kin::JointAngles> clear_legs(const kin::JointAngles& from,
                                                         const kin::JointAngles& to,
                                                         const Sweep& sweep) const;
  [[nodiscard]] bool sweeps_through(const kin::JointAngles& a, const kin::JointAngles& b,
                                    const KeepOut& column, double held) const;
  // The grasp shape at `point` (world) for a block at `yaw`, then vertical_visit; IK errors
  // are prefixed with `what`.
  void visit(kin::JointAngles& q, const Eigen::Vector3d& point, double yaw, bool either_pair,
             std::optional<double> pitch, const Sweep& sweep, const std::string& what,
             PlanStep::Kind action, const char* up, PickPlacePlan& plan) const;
  void lift_to_safe_height(kin::JointAngles& q, PickPlacePlan& plan) const;
  void append_move(kin::JointAngles& q, const kin::JointAngles& goal, const char* label,
                   PickPlacePlan& plan) const;
  void append_line(kin::JointAngles& q, const IkTarget& target, const char* label,
                   PickPlacePlan& plan) const;
  [[nodiscard]] IkTarget base_target(const Eigen::Vector3d& world_point, double pitch,
                                     double world_yaw, bool fold) const;

  ArmConfig config_;
  PickPlaceOptions options_;
  kin::ArmKinematics fk_;
  InverseKinematics ik_;
  JointPlanner joints_;
  CartesianPlanner lines_;
};

// A planned move the controller accepted but did not finish (ABORTED, PREEMPTED): the arm
// holds where it stopped. Planning errors are plain armlab::Error.
class MoveAborted : public Error {
 public:
  using Error::Error;
};

// Runs a plan on the controller step by step: each move as a trajectory awaited to its
// result, each gripper action waited on until the fingers stop (at most `gripper_timeout`).
// `progress` hears each step as it finishes, with the gripper angle after gripper steps.
// Throws MoveAborted naming the step when a move does not succeed.
struct StepReport {
  const PlanStep* step = nullptr;
  std::string state;   // SUCCEEDED, or the gripper step's "done"
  double gripper = 0;  // [rad] the gripper joint after the step
};
void execute_plan(ControllerClient& client, const ArmConfig& config, const PickPlacePlan& plan,
                  const std::function<void(const StepReport&)>& progress = {},
                  std::chrono::milliseconds gripper_timeout = std::chrono::milliseconds(3000));

// The world-frame tool target as the IK's base-frame one (a yaw given in the world turned
// into the base frame).
[[nodiscard]] IkTarget world_to_base_target(const kin::ArmKinematics& kinematics,
                                            const Eigen::Vector3d& world_point, double pitch,
                                            double world_yaw);

}  // namespace armlab::host
