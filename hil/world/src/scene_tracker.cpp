#include "armlab/hil/scene_tracker.hpp"

namespace armlab::hil {

std::uint64_t SceneTracker::changes() const noexcept {
  const WorldEvents& e = world_.events();
  return e.grasps + e.releases + e.knocks + e.topples;
}

void SceneTracker::loaded(double time, std::optional<ContestOrigin> origin) {
  scene_time_ = last_change_time_ = time;
  changes_ = changes();  // the load resets the world's events
  tool_seen_ = false;
  origin_ = origin;
}

void SceneTracker::observe(double time) {
  const std::uint64_t now = changes();
  if (now != changes_) {
    changes_ = now;
    last_change_time_ = time;
  }
  const Eigen::Vector3d p = world_.tool().translation();
  if (!tool_seen_) {
    tool_min_ = tool_max_ = p;
    tool_seen_ = true;
    return;
  }
  tool_min_ = tool_min_.cwiseMin(p);
  tool_max_ = tool_max_.cwiseMax(p);
}

}  // namespace armlab::hil
