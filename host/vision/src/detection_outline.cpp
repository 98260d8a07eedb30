// The block detector's outlines: a top face's mask to its outline on the face's own plane,
// with the points on occluding edges marked (see detection_parts.hpp).
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "detection_parts.hpp"

namespace armlab::host::vision::detail {
namespace {

// The outline of one face along its contour (ROI coordinates); `own`: the face's pixels.
std::optional<Outline> outline_along(const std::vector<cv::Point>& contour, const cv::Mat& own,
                                     const cv::Rect& roi, const FrameMaps& f) {
  const DetectorOptions& o = f.options;
  const cv::Mat hR = f.height(roi);
  Outline out;
  out.own = own;
  out.pixels = cv::countNonZero(own);
  if (out.pixels < o.min_pixels) return std::nullopt;
  std::vector<float> fz;
  fz.reserve(static_cast<std::size_t>(out.pixels));
  for (int r = 0; r < own.rows; ++r) {
    const auto* m = own.ptr<std::uint8_t>(r);
    const auto* h = hR.ptr<float>(r);
    for (int c = 0; c < own.cols; ++c)
      if (m[c]) fz.push_back(h[c]);
  }
  const auto mid = fz.begin() + static_cast<std::ptrdiff_t>(fz.size() / 2);
  std::nth_element(fz.begin(), mid, fz.end());
  out.z = *mid;

  const double sign = cv::contourArea(contour, true) > 0 ? 1.0 : -1.0;
  const std::size_t m = contour.size();
  out.world.reserve(m);
  out.occluded.reserve(m);
  const float above = static_cast<float>(out.z + o.layer_tolerance);
  const cv::Point2d origin(roi.x, roi.y);
  for (std::size_t i = 0; i < m; ++i) {
    const cv::Point a = contour[(i + m - 2) % m], b = contour[(i + 2) % m];
    const cv::Point2d tan(b.x - a.x, b.y - a.y);
    const double len = std::hypot(tan.x, tan.y);
    const cv::Point2d out_dir =
        len > 0 ? cv::Point2d(tan.y, -tan.x) * (sign / len) : cv::Point2d(0, 0);
    const cv::Point2d px = cv::Point2d(contour[i].x, contour[i].y) + origin;
    bool hidden = false;
    for (int step = 1; step <= o.occlusion_reach_px && !hidden; ++step) {
      const cv::Point q(static_cast<int>(std::lround(px.x + out_dir.x * step)),
                        static_cast<int>(std::lround(px.y + out_dir.y * step)));
      if (q.x < 0 || q.y < 0 || q.x >= f.height.cols || q.y >= f.height.rows) continue;
      hidden = f.height.at<float>(q) > above || f.arm_mask.at<std::uint8_t>(q) != 0;
      if (!hidden) {
        // Something higher that is not paint (a block's dark side, unpainted things).
        const std::uint16_t d = f.near_depth.at<std::uint16_t>(q);
        if (d != 0 && d != 65535)
          hidden = f.calibration.pixel_to_world(cv::Point2d(q.x, q.y), d * 1e-3).z() > above;
      }
    }
    const auto w = f.calibration.pixel_to_plane(px + out_dir * o.edge_push_px, out.z);
    if (!w) continue;
    out.world.emplace_back(static_cast<float>(w->x() * 1e3), static_cast<float>(w->y() * 1e3));
    out.occluded.push_back(hidden ? 1 : 0);
    out.hidden += hidden ? 1 : 0;
  }
  if (out.world.size() < 8) return std::nullopt;
  std::vector<cv::Point2f> hull;
  cv::convexHull(out.world, hull);
  out.area_mm2 = std::abs(cv::contourArea(hull));
  return out;
}

}  // namespace

cv::Mat filled_within(const std::vector<cv::Point>& contour, const cv::Mat& mask) {
  cv::Mat inside(mask.size(), CV_8UC1, cv::Scalar(0));
  cv::drawContours(inside, std::vector<std::vector<cv::Point>>{contour}, 0, cv::Scalar(255),
                   cv::FILLED);
  return inside & mask;
}

std::vector<Outline> outlines_of(cv::Mat face, const cv::Rect& roi, const FrameMaps& f) {
  const DetectorOptions& o = f.options;
  const cv::Mat cR = f.balanced(roi), hR = f.height(roi);
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  {
    const cv::Rect box = cv::boundingRect(face);
    std::vector<int> bright;
    for (int r = box.y; r < box.y + box.height; ++r)
      for (int c = box.x; c < box.x + box.width; ++c)
        if (face.at<std::uint8_t>(r, c)) {
          const cv::Vec3b& p = cR.at<cv::Vec3b>(r, c);
          bright.push_back(p[0] + p[1] + p[2]);
        }
    if (bright.empty()) return {};
    const auto bm = bright.begin() + static_cast<std::ptrdiff_t>(bright.size() / 2);
    std::nth_element(bright.begin(), bm, bright.end());
    const double limit = o.side_shade * *bm;
    for (int r = box.y; r < box.y + box.height; ++r)
      for (int c = box.x; c < box.x + box.width; ++c)
        if (face.at<std::uint8_t>(r, c)) {
          const cv::Vec3b& p = cR.at<cv::Vec3b>(r, c);
          if (p[0] + p[1] + p[2] < limit) face.at<std::uint8_t>(r, c) = 0;
        }
    cv::morphologyEx(face, face, cv::MORPH_CLOSE, kernel);
    cv::morphologyEx(face, face, cv::MORPH_OPEN, kernel);
  }
  std::vector<std::vector<cv::Point>> inner;
  cv::findContours(face, inner, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  std::vector<Outline> faces;
  for (const auto& contour : inner) {
    if (contour.size() < 20) continue;
    if (auto one = outline_along(contour, filled_within(contour, face), roi, f))
      faces.push_back(std::move(*one));
  }
  return faces;
}

}  // namespace armlab::host::vision::detail
