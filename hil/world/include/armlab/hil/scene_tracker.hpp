// What the ground truth adds to the world for judging a run (docs/contests.md): when the
// scene was loaded and what contest it was generated for, when the board last changed, and
// the tool point's extremes since the load. It stands between the bus and the world: the
// bus steps the world through it (ServoBus::attach(&tracker)), so the world's physics stays
// as it is and every step is seen.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "armlab/common/contests.hpp"
#include "armlab/hil/bus.hpp"
#include "armlab/hil/world.hpp"

namespace armlab::hil {

// The contest, level, seed and cube count a scene was generated for (contest_scenes.hpp).
struct ContestOrigin {
  contest::Contest contest = contest::Contest::kPickNSort;
  int level = 1;
  std::uint64_t seed = 0;
  int blocks = 0;  // the cubes and shapes placed
};

class SceneTracker : public JointContact {
 public:
  explicit SceneTracker(World& world) : world_(world) {}

  // A scene was loaded into the world at emulator time `time` [s] (and, when `origin` is
  // given, generated for that contest): the change time starts there, the extremes anew.
  void loaded(double time, std::optional<ContestOrigin> origin = std::nullopt);
  // After a world step at `time` [s]: a grasp, release, knock or topple since the last step
  // is a change; the tool point widens the extremes.
  void observe(double time);

  // JointContact: the world's, then observe().
  void travel(std::size_t joint, double& lower, double& upper) const override {
    world_.travel(joint, lower, upper);
  }
  void after_step(const std::vector<JointState>& joints, double time) override {
    world_.after_step(joints, time);
    observe(time);
  }

  [[nodiscard]] World& world() noexcept { return world_; }
  [[nodiscard]] const World& world() const noexcept { return world_; }
  [[nodiscard]] double scene_time() const noexcept { return scene_time_; }              // [s]
  [[nodiscard]] double last_change_time() const noexcept { return last_change_time_; }  // [s]
  // The tool point's least and greatest world x, y, z since the load [m]; false before the
  // first step after it.
  [[nodiscard]] bool tool_seen() const noexcept { return tool_seen_; }
  [[nodiscard]] const Eigen::Vector3d& tool_min() const noexcept { return tool_min_; }
  [[nodiscard]] const Eigen::Vector3d& tool_max() const noexcept { return tool_max_; }
  [[nodiscard]] const std::optional<ContestOrigin>& origin() const noexcept { return origin_; }

 private:
  [[nodiscard]] std::uint64_t changes() const noexcept;

  World& world_;
  double scene_time_ = 0;
  double last_change_time_ = 0;
  std::uint64_t changes_ = 0;  // grasps + releases + knocks + topples at the last look
  bool tool_seen_ = false;
  Eigen::Vector3d tool_min_ = Eigen::Vector3d::Zero(), tool_max_ = Eigen::Vector3d::Zero();
  std::optional<ContestOrigin> origin_;
};

}  // namespace armlab::hil
