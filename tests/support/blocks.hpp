// Blocks for the twin's tests: an upright cube by its colour, edge, centre and yaw.
#pragma once

#include <Eigen/Geometry>

#include "armlab/hil/scene.hpp"

namespace armlab::test {

// A cube of edge `size` [m] resting with its bottom at height `z` [m], its centre over
// (x, y) [m], turned `yaw` [rad] about +z.
inline hil::Block cube(int id, hil::Colour colour, double size, double x, double y, double yaw,
                       double z = 0) {
  hil::Block b;
  b.id = id;
  b.colour = colour;
  b.size = size;
  b.pose = Eigen::Isometry3d::Identity();
  b.pose.translation() = Eigen::Vector3d(x, y, z + size / 2);
  b.pose.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return b;
}

}  // namespace armlab::test
