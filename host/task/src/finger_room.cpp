#include "armlab/host/task/finger_room.hpp"

#include <cmath>

#include "armlab/common/kinematics.hpp"

namespace armlab::host::task {

FingerShape finger_shape(const ArmConfig& config) {
  FingerShape f;
  f.inner = config.gripper.finger_max - config.gripper.pad_thickness;
  return f;
}

namespace {

// Whether point p lies inside the square of half edge h centred at c with yaw a.
bool in_square(const Eigen::Vector2d& p, const Eigen::Vector2d& c, double h, double a) {
  const Eigen::Vector2d d = p - c;
  const double u = d.x() * std::cos(a) + d.y() * std::sin(a);
  const double v = -d.x() * std::sin(a) + d.y() * std::cos(a);
  return std::abs(u) <= h && std::abs(v) <= h;
}

}  // namespace

int finger_collisions(const WorldModel& model, const FingerShape& f, const Eigen::Vector2d& xy,
                      double yaw, double grasp_z, int ignore) {
  return static_cast<int>(finger_hits(model, f, xy, yaw, grasp_z, ignore).size());
}

std::vector<int> finger_hits(const WorldModel& model, const FingerShape& f,
                             const Eigen::Vector2d& xy, double yaw, double grasp_z, int ignore) {
  // The closing direction is the faces' normal at `yaw`; each finger a slab beyond the pad.
  const Eigen::Vector2d close(std::cos(yaw), std::sin(yaw));
  const Eigen::Vector2d across(-close.y(), close.x());
  std::vector<int> hits;
  for (const TrackedBlock& b : model.blocks()) {
    if (b.id == ignore || b.top_centre.z() <= grasp_z) continue;
    if ((b.xy() - xy).norm() > f.inner + f.thickness + f.width + b.radius() + f.margin) continue;
    const double h = b.edge / 2 + f.margin;
    bool hit = false;
    for (int side : {-1, 1}) {
      for (int i = 0; i <= 4 && !hit; ++i) {
        for (int k = 0; k <= 4 && !hit; ++k) {
          const double along = f.inner + f.thickness * i / 4.0;
          const double off = f.width * (k / 4.0 - 0.5);
          const Eigen::Vector2d p = xy + side * along * close + off * across;
          hit = in_square(p, b.xy(), h, b.yaw);
        }
      }
    }
    if (hit) hits.push_back(b.id);
  }
  return hits;
}

bool choose_pair(const WorldModel& model, const FingerShape& fingers, const Eigen::Vector2d& xy,
                 double grasp_z, int ignore, double& yaw, bool& either_pair) {
  const int first = finger_collisions(model, fingers, xy, yaw, grasp_z, ignore);
  const int second = finger_collisions(model, fingers, xy, yaw + kPi / 2, grasp_z, ignore);
  if (first == 0 && second == 0) {
    either_pair = true;
    return true;
  }
  either_pair = false;
  if (first == 0) return true;
  if (second == 0) {
    yaw += kPi / 2;
    return true;
  }
  return false;
}

}  // namespace armlab::host::task
