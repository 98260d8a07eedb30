// Click to grab and drop: a pixel of the camera's image (and the depth there) to the world
// point it shows, the block under it, and where a second pixel puts it: on the board at that
// point, or on top of the block or stack that point is on, at its measured height.
//
// The world point of a pixel comes from the frame's depth (the median of the valid depths
// in a small window around it, so that a pixel on an edge or a hole in the depth still
// answers), through the calibration; where the window has no depth, from the ray's meeting
// with the board plane.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "armlab/host/motion/pick_place.hpp"
#include "armlab/host/task/cell.hpp"
#include "armlab/host/task/contest_plan.hpp"
#include "armlab/host/task/world_model.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "armlab/host/vision/frame_source.hpp"

namespace armlab::host::task {

// The world point [m] pixel (u, v) shows; throws armlab::Error naming the pixel when it is
// outside the image or its ray misses the board.
[[nodiscard]] Eigen::Vector3d click_to_world(const vision::FrameData& frame,
                                             const vision::Calibration& calibration,
                                             const cv::Point2d& pixel, int window = 5);

// The block whose top face holds `point` (within its half edge and `margin` horizontally,
// its top within `margin` + 15 mm vertically), the highest such; nullopt for none.
[[nodiscard]] std::optional<int> block_at(const WorldModel& model, const Eigen::Vector3d& point,
                                          double margin = 0.006);

// Where a drop at `point` puts a block: on top of the block there (its top centre and yaw),
// else on the board at the point.
[[nodiscard]] PlaceTarget drop_at(const WorldModel& model, const Eigen::Vector3d& point,
                                  int moving = -1);

struct ClickResult {
  bool picked = false, placed = false;
  std::string block;                               // "red large"
  Eigen::Vector3d from = Eigen::Vector3d::Zero();  // [m] the picked block's top centre
  PlaceTarget to;
  double opening = 0;  // [m] the pads after the grasp
  std::string why;     // when something did not happen
};

// The first click picks the block under it; the second, when given, places it. The frame is
// taken with the arm at the look pose, and both clicks are read on it. Throws armlab::Error
// when no block is under the first click (naming the world point).
ClickResult click_grab_drop(Cell& cell, const cv::Point2d& grab,
                            const std::optional<cv::Point2d>& drop);

}  // namespace armlab::host::task
