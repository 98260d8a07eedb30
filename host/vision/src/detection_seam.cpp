// The seam between two touching cubes, and the bar that has none (see detection_parts.hpp).
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "detection_parts.hpp"

namespace armlab::host::vision::detail {
namespace {

// The pixel of a world point, nullopt off the frame.
std::optional<cv::Point> pixel_of(const cv::Point2d& mm, double z, const FrameMaps& f) {
  const auto px = f.calibration.world_to_pixel(Eigen::Vector3d(mm.x * 1e-3, mm.y * 1e-3, z));
  if (!px) return std::nullopt;
  const cv::Point p(static_cast<int>(std::lround(px->x)), static_cast<int>(std::lround(px->y)));
  if (p.x < 0 || p.y < 0 || p.x >= f.balanced.cols || p.y >= f.balanced.rows) return std::nullopt;
  return p;
}

double brightness(const cv::Point& p, const FrameMaps& f) {
  const cv::Vec3b c = f.balanced.at<cv::Vec3b>(p);
  return double(c[0]) + double(c[1]) + double(c[2]);
}

}  // namespace

bool bar_footprint(const Outline& face) {
  const cv::RotatedRect rect = cv::minAreaRect(face.world);
  const double a = std::max(rect.size.width, rect.size.height);
  const double b = std::min(rect.size.width, rect.size.height);
  const double s = workspace::kSmallBlock * 1e3;  // [mm]
  return std::abs(b - s) < kBarTolerance && std::abs(a - 2 * s) < kBarTolerance;
}

SeamSeen seam_between(const DetectedBlock& a, const DetectedBlock& b, double z,
                      const FrameMaps& f) {
  const cv::Point2d ca(a.top_centre.x() * 1e3, a.top_centre.y() * 1e3);
  const cv::Point2d cb(b.top_centre.x() * 1e3, b.top_centre.y() * 1e3);
  const cv::Point2d d = cb - ca;
  const double len = std::hypot(d.x, d.y);
  SeamSeen out;
  if (len < 1.0) return out;
  std::vector<double> ratios;
  const cv::Point2d across = d / len;            // from a to b, across the seam
  const cv::Point2d along(-across.y, across.x);  // along the seam
  const cv::Point2d mid = (ca + cb) / 2;
  const double half = std::min(workspace::edge_of(a.size), workspace::edge_of(b.size)) * 5e2;
  for (double s = -(half - 4.0); s <= half - 4.0 + 1e-9; s += 1.0) {
    const cv::Point2d on = mid + s * along;
    const auto l = pixel_of(on - 5.0 * across, z, f), r = pixel_of(on + 5.0 * across, z, f);
    if (!l || !r) continue;
    const double flank = (brightness(*l, f) + brightness(*r, f)) / 2;
    double darkest = 1e9, lowest = 1e9;
    for (double t = -1.0; t <= 1.0 + 1e-9; t += 0.5) {
      const auto p = pixel_of(on + t * across, z, f);
      if (!p) continue;
      darkest = std::min(darkest, brightness(*p, f));
      const float h = f.height.at<float>(*p);
      lowest = std::min(lowest, h < 0 ? -1.0 : double(h));
    }
    ++out.samples;
    ratios.push_back(darkest / std::max(1.0, flank));
    out.deep += lowest < z - kSeamDepth ? 1 : 0;
  }
  if (!ratios.empty()) {
    const auto median = ratios.begin() + static_cast<std::ptrdiff_t>(ratios.size() / 2);
    std::nth_element(ratios.begin(), median, ratios.end());
    out.shade = *median;
  }
  return out;
}

}  // namespace armlab::host::vision::detail
