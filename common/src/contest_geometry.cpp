#include "armlab/common/contest_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "armlab/common/error.hpp"

namespace armlab::contest {

bool StartRegion::contains(double x, double y) const noexcept {
  const double r = std::hypot(x, y);
  return x >= x_min && x <= x_max && y >= y_min && y <= y_max && r >= r_min && r <= r_max;
}

ToolBox tool_box(const workspace::Board& board) {
  if (board.tags.empty()) throw Error("pick 'n stack's tool box: the board has no tags");
  constexpr double kInf = std::numeric_limits<double>::infinity();
  ToolBox box{kInf, -kInf, kInf, -kInf, kToolBoxHeight};
  const double h = board.tag_size * 9.0 / 10.0;  // half the printed square
  for (const workspace::BoardTag& t : board.tags) {
    const double c = std::cos(t.yaw), s = std::sin(t.yaw);
    for (const double u : {-h, h}) {
      for (const double v : {-h, h}) {
        const double x = t.centre.x() + c * u - s * v, y = t.centre.y() + s * u + c * v;
        box.x_min = std::min(box.x_min, x);
        box.x_max = std::max(box.x_max, x);
        box.y_min = std::min(box.y_min, y);
        box.y_max = std::max(box.y_max, y);
      }
    }
  }
  return box;
}

}  // namespace armlab::contest
