#include "armlab/host/task/world_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace armlab::host::task {

WorldModel::WorldModel(workspace::Board board, WorldModelOptions options)
    : board_(std::move(board)), options_(options) {}

namespace {

TrackedBlock from_detection(const vision::DetectedBlock& d) {
  TrackedBlock b;
  b.colour = d.colour;
  b.size = d.size;
  b.distractor = d.distractor;
  b.shape = d.shape;
  b.top_centre = d.top_centre;
  b.yaw = d.yaw;
  b.level = d.level;
  b.edge = workspace::edge_of(d.size);
  // Another shape: its measured size, unless within 3 mm of the class's (as it was made).
  if (d.distractor && std::abs(d.edge_mm * 1e-3 - b.edge) > 0.003)
    b.edge = std::max(d.edge_mm * 1e-3, workspace::kSmallBlock);
  return b;
}

}  // namespace

void WorldModel::update(const std::vector<vision::DetectedBlock>& detections) {
  ++frames_;
  std::vector<bool> matched(blocks_.size(), false);
  std::vector<TrackedBlock> added;
  for (const vision::DetectedBlock& d : detections) {
    int best = -1;
    double best_distance = options_.match_distance;
    for (std::size_t i = 0; i < blocks_.size(); ++i) {
      const TrackedBlock& b = blocks_[i];
      if (matched[i] || b.colour != d.colour || b.size != d.size || b.distractor != d.distractor ||
          b.shape != d.shape)
        continue;
      const double distance = (b.top_centre - d.top_centre).norm();
      if (distance < best_distance) best_distance = distance, best = static_cast<int>(i);
    }
    TrackedBlock seen = from_detection(d);
    if (best < 0) {
      seen.id = next_id_++;
      seen.seen = 1;
      added.push_back(seen);
      continue;
    }
    const auto i = static_cast<std::size_t>(best);
    matched[i] = true;
    seen.id = blocks_[i].id;
    seen.seen = blocks_[i].seen + 1;
    blocks_[i] = seen;
  }
  for (std::size_t i = 0; i < blocks_.size(); ++i)
    if (!matched[i]) ++blocks_[i].missed;
  std::erase_if(blocks_, [&](const TrackedBlock& b) { return b.missed >= options_.forget_after; });
  blocks_.insert(blocks_.end(), added.begin(), added.end());
}

void WorldModel::forget(int id) {
  std::erase_if(blocks_, [id](const TrackedBlock& b) { return b.id == id; });
}

const TrackedBlock* WorldModel::find(int id) const {
  for (const TrackedBlock& b : blocks_)
    if (b.id == id) return &b;
  return nullptr;
}

double WorldModel::top_near(const Eigen::Vector2d& xy, double radius, int ignore) const {
  double top = 0;
  for (const TrackedBlock& b : blocks_) {
    if (b.id == ignore) continue;
    if ((b.xy() - xy).norm() < radius + b.radius()) top = std::max(top, b.top_centre.z());
  }
  return top;
}

double WorldModel::clearance_at(const Eigen::Vector2d& xy, int ignore, double z_min) const {
  double nearest = std::numeric_limits<double>::infinity();
  for (const TrackedBlock& b : blocks_) {
    if (b.id == ignore || b.top_centre.z() < z_min) continue;
    nearest = std::min(nearest, (b.xy() - xy).norm() - b.radius());
  }
  return nearest;
}

bool WorldModel::covered(const TrackedBlock& b) const {
  constexpr double kResting = 0.010;  // [m] a bottom this far under b's top still rests on it
  for (const TrackedBlock& o : blocks_) {
    if (o.id == b.id || o.bottom() < b.top_centre.z() - kResting) continue;
    if ((o.xy() - b.xy()).norm() < b.radius()) return true;
  }
  return false;
}

bool WorldModel::is_free(const Eigen::Vector2d& xy, double radius, double clearance,
                         int ignore) const {
  // On the board (the footprint; the board's edge needs no clearance).
  if (xy.x() - radius < board_.x_min || xy.x() + radius > board_.x_max ||
      xy.y() - radius < board_.y_min || xy.y() + radius > board_.y_max)
    return false;
  const double r = radius + clearance;
  const auto box_near = [&](double x0, double x1, double y0, double y1) {
    const double dx = std::max({x0 - xy.x(), 0.0, xy.x() - x1});
    const double dy = std::max({y0 - xy.y(), 0.0, xy.y() - y1});
    return std::hypot(dx, dy) < r;
  };
  if (box_near(board_.base_x_min, board_.base_x_max, board_.base_y_min, board_.base_y_max))
    return false;
  // The printed tag is 9/5 of the square libapriltag reports (board.yaml).
  const double tag_half = board_.tag_size * 0.9;
  for (const workspace::BoardTag& t : board_.tags) {
    if (box_near(t.centre.x() - tag_half, t.centre.x() + tag_half, t.centre.y() - tag_half,
                 t.centre.y() + tag_half))
      return false;
  }
  return clearance_at(xy, ignore) >= r;
}

bool WorldModel::is_free_square(const Eigen::Vector2d& xy, double half, double yaw,
                                double clearance, int ignore) const {
  // The board, the base and the tags with the square's disc and no clearance among blocks.
  const double radius = half * std::sqrt(2.0);
  WorldModel bare(board_, options_);
  if (!bare.is_free(xy, radius, clearance)) return false;
  // Half a square's extent along the direction at angle `a`, the square at `yaw`.
  const auto extent = [](double h, double square_yaw, double a) {
    return h * (std::abs(std::cos(a - square_yaw)) + std::abs(std::sin(a - square_yaw)));
  };
  for (const TrackedBlock& b : blocks_) {
    if (b.id == ignore) continue;
    const Eigen::Vector2d d = b.xy() - xy;
    const double dist = d.norm();
    if (dist > radius + b.radius() + clearance) continue;
    const double a = std::atan2(d.y(), d.x());
    if (dist < extent(half, yaw, a) + extent(b.edge / 2, b.yaw, a) + clearance) return false;
  }
  return true;
}

}  // namespace armlab::host::task
