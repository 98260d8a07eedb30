#include "armlab/host/task/click.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "armlab/common/error.hpp"

namespace armlab::host::task {

namespace {

std::string px(const cv::Point2d& p) {
  std::ostringstream s;
  s << "pixel (" << p.x << ", " << p.y << ")";
  return s.str();
}

}  // namespace

Eigen::Vector3d click_to_world(const vision::FrameData& frame,
                               const vision::Calibration& calibration, const cv::Point2d& pixel,
                               int window) {
  const int cols = frame.colour.cols, rows = frame.colour.rows;
  if (!(pixel.x >= 0 && pixel.y >= 0 && pixel.x <= cols - 1 && pixel.y <= rows - 1))
    throw Error(px(pixel) + " is outside the " + std::to_string(cols) + "x" + std::to_string(rows) +
                " image");
  const int u = static_cast<int>(std::lround(pixel.x)), v = static_cast<int>(std::lround(pixel.y));
  std::vector<std::uint16_t> depths;
  if (!frame.depth.empty()) {
    const int h = window / 2;
    for (int r = std::max(0, v - h); r <= std::min(rows - 1, v + h); ++r)
      for (int c = std::max(0, u - h); c <= std::min(cols - 1, u + h); ++c)
        if (const std::uint16_t d = frame.depth.at<std::uint16_t>(r, c); d > 0) depths.push_back(d);
  }
  if (!depths.empty()) {
    std::nth_element(depths.begin(), depths.begin() + static_cast<long>(depths.size() / 2),
                     depths.end());
    return calibration.pixel_to_world(pixel, depths[depths.size() / 2] * 1e-3);
  }
  const auto on_board = calibration.pixel_to_plane(pixel, 0.0);
  if (!on_board) throw Error(px(pixel) + ": no depth there and its ray misses the board");
  return *on_board;
}

std::optional<int> block_at(const WorldModel& model, const Eigen::Vector3d& point, double margin) {
  const TrackedBlock* best = nullptr;
  for (const TrackedBlock& b : model.blocks()) {
    const Eigen::Vector2d d = point.head<2>() - b.xy();
    const double u = std::abs(d.x() * std::cos(b.yaw) + d.y() * std::sin(b.yaw));
    const double v = std::abs(-d.x() * std::sin(b.yaw) + d.y() * std::cos(b.yaw));
    if (u > b.edge / 2 + margin || v > b.edge / 2 + margin) continue;
    if (point.z() > b.top_centre.z() + margin + 0.015) continue;  // above it: not on it
    if (best == nullptr || b.top_centre.z() > best->top_centre.z()) best = &b;
  }
  if (best == nullptr) return std::nullopt;
  return best->id;
}

PlaceTarget drop_at(const WorldModel& model, const Eigen::Vector3d& point, int moving) {
  PlaceTarget t;
  const std::optional<int> under = block_at(model, point);
  if (under && *under != moving) {
    const TrackedBlock* b = model.find(*under);
    t.surface = b->top_centre;
    t.yaw = b->yaw;
    return t;
  }
  t.surface = Eigen::Vector3d(point.x(), point.y(), 0.0);
  return t;
}

namespace {

// Runs `step`; when the controller faulted or aborted the move under it, clears the fault,
// waits for the arm to rest and runs it again (twice at most), as the sequencer does.
template <class Step>
auto recovering(Cell& cell, Step step) {
  for (int tries = 0;; ++tries) {
    try {
      return step();
    } catch (const std::exception& e) {
      const bool aborted = dynamic_cast<const MoveAborted*>(&e) != nullptr;
      const bool refused = dynamic_cast<const CommandRejected*>(&e) != nullptr;
      if (tries >= 2 || !(aborted || refused)) throw;
      if (!cell.clear_fault() && !aborted) throw;
      cell.wait_until_still();
    }
  }
}

}  // namespace

ClickResult click_grab_drop(Cell& cell, const cv::Point2d& grab,
                            const std::optional<cv::Point2d>& drop) {
  recovering(cell, [&] {
    cell.go_to_look_pose();
    return 0;
  });
  const Cell::Sight sight = cell.sight_here();
  WorldModel model(cell.options().board);
  model.update(sight.blocks);
  const vision::Calibration& cal = cell.options().calibration;
  const Eigen::Vector3d at = click_to_world(sight.frame, cal, grab);
  const std::optional<int> id = block_at(model, at);
  if (!id)
    throw Error("no block under " + px(grab) + " (the world point " + mm_xyz(at) + "); " +
                std::to_string(model.blocks().size()) + " blocks seen");
  const TrackedBlock& b = *model.find(*id);
  ClickResult r;
  r.block = name_of(b);
  r.from = b.top_centre;
  std::optional<PlaceTarget> to;
  if (drop) to = drop_at(model, click_to_world(sight.frame, cal, *drop), b.id);
  const Grasp g = recovering(cell, [&] { return cell.pick(pick_of(b)); });
  r.opening = g.opening;
  r.picked = g.held;
  if (!g.held) {
    r.why = "the grasp held nothing (pads " + std::to_string(g.opening * 1e3) + " mm apart)";
    cell.open_gripper();
    return r;
  }
  if (!to) return r;
  r.to = *to;
  recovering(cell, [&] {
    cell.place(*to, b.edge);
    return 0;
  });
  r.placed = true;
  return r;
}

}  // namespace armlab::host::task
