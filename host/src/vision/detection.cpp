// Block detection: see detection.hpp for the method.
#include "armlab/host/vision/detection.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <utility>

#include "armlab/hil/camera.hpp"

namespace armlab::host::vision {
namespace {

constexpr double kPi = 3.14159265358979323846;

double hue_of(const cv::Vec3b& bgr) {
  cv::Mat px(1, 1, CV_8UC3, cv::Scalar(bgr[0], bgr[1], bgr[2]));
  cv::Mat hsv;
  cv::cvtColor(px, hsv, cv::COLOR_BGR2HSV);
  return hsv.at<cv::Vec3b>(0, 0)[0];
}

double hue_distance(double a, double b) {
  const double d = std::abs(a - b);
  return std::min(d, 180 - d);
}

// Folds an angle into [-pi/4, pi/4).
double fold_quarter(double a) {
  const double q = kPi / 2;
  a = std::fmod(a + kPi / 4, q);
  if (a < 0) a += q;
  return a - kPi / 4;
}

// Stack level under a top of edge `size` [m] at height `h` [m]: the number of cubes
// (25 or 38 mm, the same or larger size below) whose heights sum closest to h - size.
int level_of(double h, double size) {
  const double below = h - size;
  int best = 0;
  double best_err = std::abs(below);
  for (int n = 1; n <= 6; ++n) {
    const int k_min = size > 0.03 ? n : 0;  // a large top: only large below
    for (int k = k_min; k <= n; ++k) {
      const double s = (n - k) * workspace::kSmallBlock + k * workspace::kLargeBlock;
      const double e = std::abs(below - s);
      if (e < best_err - 1e-4) {
        best_err = e;
        best = n;
      }
    }
  }
  return best;
}

// Per-channel gains (B, G, R) that bring the board's mat, as this frame shows it, to its
// reference colour: the light's brightness and colour cast measured on a surface known to be
// grey. Samples every 8th pixel whose depth puts it on the board plane inside the board's
// extent; the median per channel ignores grid lines, tags and blocks. Gains of 1 when fewer
// than 200 samples are found (e.g. a view without the board).
cv::Scalar board_gains(const cv::Mat& colour, const cv::Mat& depth_mm, const Calibration& cal,
                       const DetectorOptions& o) {
  std::array<std::vector<int>, 3> ch;
  for (int r = 4; r < colour.rows; r += 8) {
    for (int c = 4; c < colour.cols; c += 8) {
      const std::uint16_t d = depth_mm.at<std::uint16_t>(r, c);
      if (d == 0) continue;
      const Eigen::Vector3d w = cal.pixel_to_world(cv::Point2d(c, r), d * 1e-3);
      if (std::abs(w.z()) > 0.004 || w.x() < o.board_x_min || w.x() > o.board_x_max ||
          w.y() < o.board_y_min || w.y() > o.board_y_max)
        continue;
      const cv::Vec3b& p = colour.at<cv::Vec3b>(r, c);
      for (std::size_t k = 0; k < 3; ++k) ch[k].push_back(p[static_cast<int>(k)]);
    }
  }
  cv::Scalar gains(1, 1, 1);
  if (ch[0].size() < 200) return gains;
  for (std::size_t k = 0; k < 3; ++k) {
    auto mid = ch[k].begin() + static_cast<std::ptrdiff_t>(ch[k].size() / 2);
    std::nth_element(ch[k].begin(), mid, ch[k].end());
    gains[static_cast<int>(k)] = std::clamp(o.board_bgr[k] / std::max(1.0, double(*mid)), 0.3, 3.0);
  }
  return gains;
}

// A square's (or rectangle's) four sides fitted to outline points on the top's plane:
// the sides' lines u = offset[0], v = offset[1], u = offset[2], v = offset[3] in the frame
// at `centre` rotated by `theta` (u along theta, v 90 degrees left of it).
struct SideFit {
  double theta = 0;                // [rad]
  cv::Point2d centre;              // [mm] world x, y
  std::array<double, 4> offset{};  // [mm]
  std::array<int, 4> inliers{};    // points on each side that the lines were fitted to
  std::array<double, 4> span{};    // [mm] extent of those points along their side
  double rms = 0;                  // [mm] residual of the side points, corners and gate aside
  double inlier_share = 0;         // of the visible non-corner points, those within the gate
};

// Starting from the min-area rectangle, assigns each visible point to its nearest side
// (corners left out: the inner 75 % of each side), and solves one shared orientation and
// four offsets by least squares (two pairs of parallel lines at right angles), iterated with
// a residual gate of 3 sigma so that stray points (an anti-aliased corner, a neighbour's
// edge) do not tilt the sides. Occluded points (flag 1) bound the region but are not fitted.
SideFit fit_sides(const std::vector<cv::Point2f>& pts, const std::vector<std::uint8_t>& occluded,
                  const cv::RotatedRect& rect) {
  SideFit f;
  f.theta = rect.angle * kPi / 180;
  f.centre = rect.center;
  const double hw = rect.size.width / 2, hh = rect.size.height / 2;
  f.offset = {hw, hh, -hw, -hh};
  double gate = 1e9;
  for (int iter = 0; iter < 6; ++iter) {
    const double c = std::cos(f.theta), s = std::sin(f.theta);
    std::array<std::vector<cv::Point2d>, 4> side;
    int candidates = 0;
    const double mid_u = (f.offset[0] + f.offset[2]) / 2, half_u = (f.offset[0] - f.offset[2]) / 2;
    const double mid_v = (f.offset[1] + f.offset[3]) / 2, half_v = (f.offset[1] - f.offset[3]) / 2;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      if (occluded[i] != 0) continue;
      const double dx = pts[i].x - f.centre.x, dy = pts[i].y - f.centre.y;
      const double u = c * dx + s * dy, v = -s * dx + c * dy;
      std::size_t k = 0;
      double best = std::abs(u - f.offset[0]);
      for (std::size_t j = 1; j < 4; ++j) {
        const double e = std::abs((j % 2 == 0 ? u : v) - f.offset[j]);
        if (e < best) {
          best = e;
          k = j;
        }
      }
      const double along = k % 2 == 0 ? std::abs(v - mid_v) / std::max(half_v, 1e-6)
                                      : std::abs(u - mid_u) / std::max(half_u, 1e-6);
      if (along > 0.75) continue;
      ++candidates;
      if (best > gate) continue;
      side[k].emplace_back(u, v);
    }
    // Small rotation delta of the sides: u + delta v = d (sides 0, 2), v - delta u = d (1, 3).
    double num = 0, den = 0;
    std::array<cv::Point2d, 4> mean{};
    for (std::size_t k = 0; k < 4; ++k) {
      f.inliers[k] = static_cast<int>(side[k].size());
      if (side[k].size() < 3) continue;
      cv::Point2d m(0, 0);
      for (const auto& p : side[k]) m += p;
      m *= 1.0 / static_cast<double>(side[k].size());
      mean[k] = m;
      double lo = 1e9, hi = -1e9;
      for (const auto& p : side[k]) {
        const double du = p.x - m.x, dv = p.y - m.y;
        if (k % 2 == 0) {
          num -= du * dv;
          den += dv * dv;
        } else {
          num += dv * du;
          den += du * du;
        }
        const double a = k % 2 == 0 ? p.y : p.x;
        lo = std::min(lo, a);
        hi = std::max(hi, a);
      }
      f.span[k] = hi - lo;
    }
    const double delta = den > 1e-9 ? std::clamp(num / den, -0.2, 0.2) : 0.0;
    double sq = 0;
    int n = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      if (side[k].size() < 3) continue;
      const double d = k % 2 == 0 ? mean[k].x + delta * mean[k].y : mean[k].y - delta * mean[k].x;
      f.offset[k] = d;
      for (const auto& p : side[k]) {
        const double r = (k % 2 == 0 ? p.x + delta * p.y : p.y - delta * p.x) - d;
        sq += r * r;
        ++n;
      }
    }
    f.theta += delta;
    f.rms = n > 0 ? std::sqrt(sq / n) : 0;
    f.inlier_share = candidates > 0 ? static_cast<double>(n) / candidates : 0;
    gate = std::max(3 * f.rms, 0.6);
  }
  return f;
}

constexpr double kSmallArea = workspace::kSmallBlock * workspace::kSmallBlock * 1e6;  // [mm^2]

// Frame-wide inputs of the per-face measurement.
struct FrameMaps {
  const cv::Mat& height;      // CV_32FC1 [m] world z of paint pixels, -1 elsewhere
  const cv::Mat& arm_mask;    // CV_8UC1, non-zero on the arm
  const cv::Mat& balanced;    // CV_8UC3 the white-balanced colour frame
  const cv::Mat& near_depth;  // CV_16UC1 [mm] nearest depth in each 3 x 3, 65535 = none
  const Calibration& calibration;
  const DetectorOptions& options;
};

// A top face's outline, projected onto the face's own plane.
struct Outline {
  std::vector<cv::Point2f> world;      // [mm] world x, y of the outline, in contour order
  std::vector<std::uint8_t> occluded;  // 1: the point lies on an occluding edge
  int hidden = 0;                      // occluded points
  double z = 0;                        // [m] the face's height (median world z)
  int pixels = 0;                      // pixels of the face
  double area_mm2 = 0;                 // [mm^2] of the outline's convex hull
  cv::Mat own;                         // CV_8UC1 the face's pixels, ROI coordinates
};

// From a face's mask (ROI coordinates) to its outline. Side faces just under the top's edge
// are shaded darker than the top (which shows its paint at full brightness): pixels darker
// than side_shade of the face's median are dropped first. Contour pixel centres lie half a
// pixel inside the edge: each is pushed out by edge_push_px along its normal (the outward
// side follows from the contour's orientation). A point whose outside, 1..3 px along the
// normal, is higher than the face or is the arm lies on an occluding edge, not on the face's
// own: it bounds the region but is not fitted.
std::optional<Outline> outline_along(const std::vector<cv::Point>& contour, const cv::Mat& own,
                                     const cv::Rect& roi, const FrameMaps& f);

// The pixels of `mask` inside `contour` (filled), as a new mask of the same size.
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

// Measures a top face from its outline: the min-area rectangle (or `start`), the sides fitted
// to the visible outline, size class, centre, yaw, level, the distractor tests and a
// confidence. nullopt for what is not a top: a sliver (a side face, a covered block's rim) or
// a face whose centre is under something higher (a block on it, a block in front of it).
std::optional<DetectedBlock> judge(const Outline& face, const std::optional<cv::RotatedRect>& start,
                                   std::size_t colour_index, const FrameMaps& f) {
  const DetectorOptions& o = f.options;
  if (face.world.size() - static_cast<std::size_t>(face.hidden) < 8) return std::nullopt;
  const cv::RotatedRect rect = start ? *start : cv::minAreaRect(face.world);
  const double a = std::max(rect.size.width, rect.size.height);
  const double b = std::min(rect.size.width, rect.size.height);
  if (b < 12.0) return std::nullopt;  // a sliver: a side face or a covered block's rim
  const double fill = face.area_mm2 / std::max(1e-9, a * b);
  const double aspect = a / std::max(1e-9, b);
  const bool partial =
      face.hidden > static_cast<int>(o.max_occluded_share * static_cast<double>(face.world.size()));

  // The sides, fitted to the visible outline; a side counts when enough of it is seen (a third
  // of a small cube's edge).
  const SideFit fit = fit_sides(face.world, face.occluded, rect);
  std::array<bool, 4> seen{};
  for (std::size_t sd = 0; sd < 4; ++sd)
    seen[sd] = fit.inliers[sd] >= 5 && fit.span[sd] >= workspace::kSmallBlock * 1e3 / 3;
  const bool u_pair = seen[0] && seen[2], v_pair = seen[1] && seen[3];
  const double edge_u = fit.offset[0] - fit.offset[2];
  const double edge_v = fit.offset[1] - fit.offset[3];
  double edge = 0;
  if (u_pair && v_pair)
    edge = (edge_u + edge_v) / 2;
  else if (u_pair)
    edge = edge_u;
  else if (v_pair)
    edge = edge_v;
  else
    edge = a;  // no side pair seen whole: the visible extent, a lower bound
  if (edge < 12.0) return std::nullopt;  // sides that collapsed onto each other: no top
  const double mid_size = (workspace::kSmallBlock + workspace::kLargeBlock) / 2 * 1e3;
  const SizeClass size =
      std::max(edge, partial ? a : 0.0) > mid_size ? SizeClass::kLarge : SizeClass::kSmall;
  const double size_mm =
      (size == SizeClass::kLarge ? workspace::kLargeBlock : workspace::kSmallBlock) * 1e3;
  // Centre from opposite sides; from one side and the class's edge when the other is hidden.
  const auto centre_of = [&](std::size_t pos, std::size_t neg, bool pair) {
    if (pair) return (fit.offset[pos] + fit.offset[neg]) / 2;
    if (seen[pos] && !seen[neg]) return fit.offset[pos] - size_mm / 2;
    if (seen[neg] && !seen[pos]) return fit.offset[neg] + size_mm / 2;
    return (fit.offset[pos] + fit.offset[neg]) / 2;
  };
  const double cu = centre_of(0, 2, u_pair), cv_ = centre_of(1, 3, v_pair);
  const double c0 = std::cos(fit.theta), s0 = std::sin(fit.theta);
  const double cx = fit.centre.x + c0 * cu - s0 * cv_;
  const double cy = fit.centre.y + s0 * cu + c0 * cv_;
  const Eigen::Vector3d centre(cx * 1e-3, cy * 1e-3, face.z);

  // Covered: the middle of the top is under something higher that stands over the top's own
  // square (a block on it, the arm above it). Something higher in front of it, nearer the
  // camera, is seen at points off the square: the top is only partly hidden and stays.
  if (const auto px = f.calibration.world_to_pixel(centre)) {
    int over = 0, total = 0;
    const int u0 = static_cast<int>(std::lround(px->x)), v0 = static_cast<int>(std::lround(px->y));
    const double reach = size_mm / 2 + 3.0;  // [mm]
    for (int dv = -2; dv <= 2; ++dv)
      for (int du = -2; du <= 2; ++du) {
        const int u = u0 + du, v = v0 + dv;
        if (u < 0 || v < 0 || u >= f.height.cols || v >= f.height.rows) continue;
        ++total;
        if (f.arm_mask.at<std::uint8_t>(v, u) != 0) {
          ++over;
          continue;
        }
        const std::uint16_t d = f.near_depth.at<std::uint16_t>(v, u);
        if (d == 0 || d == 65535) continue;
        const Eigen::Vector3d w = f.calibration.pixel_to_world(cv::Point2d(u, v), d * 1e-3);
        if (w.z() <= face.z + o.layer_tolerance) continue;
        const double dx = w.x() * 1e3 - cx, dy = w.y() * 1e3 - cy;
        if (std::abs(c0 * dx + s0 * dy) < reach && std::abs(-s0 * dx + c0 * dy) < reach) ++over;
      }
    if (total > 0 && 2 * over > total) return std::nullopt;
  }

  DetectedBlock blk;
  blk.top_centre = centre;
  blk.yaw = fold_quarter(fit.theta);
  blk.edge_mm = edge;
  blk.size = size;
  blk.colour = workspace::kColours[colour_index];
  blk.level = level_of(face.z, size_mm * 1e-3);
  blk.pixels = face.pixels;
  blk.fill = fill;
  blk.aspect = aspect;
  blk.fit_rms_mm = fit.rms;
  blk.outline_fit = fit.inlier_share;
  blk.occluded = partial;
  // Not a cube: a round or oblong top in full view, sides that do not fit straight lines, two
  // measured edges that disagree, or an edge that is neither cube's.
  const double edge_aspect =
      u_pair && v_pair ? std::max(edge_u, edge_v) / std::max(1e-9, std::min(edge_u, edge_v)) : 1.0;
  const double size_err = std::abs(edge - size_mm) / size_mm;
  blk.distractor = fit.rms > o.max_side_rms || edge_aspect > o.max_aspect ||
                   ((u_pair || v_pair) && size_err > o.max_edge_error) ||
                   (!partial && (fill < o.min_fill || aspect > o.max_aspect));
  const double height_err = std::abs(face.z - size_mm * 1e-3 * (blk.level + 1)) / (size_mm * 1e-3);
  blk.confidence = std::clamp(1.0 - 2 * (partial ? 0.0 : size_err) - (partial ? 0.2 : 0.0) -
                                  (partial ? 0.0 : std::abs(1 - fill)) - (edge_aspect - 1) -
                                  0.5 * std::min(height_err, 0.5) - 0.2 * fit.rms,
                              0.0, 1.0);
  return blk;
}

// Touching blocks of one colour and height make one region. Tries 2, 3, 4 cubes: k-means on
// the region's pixels gives each cube's middle; each outline point goes to the nearest
// middle, and each cube's sides are fitted to its own points only (the rest counted as
// occluded), so that the seams, which the outline does not show, come from the sides seen and
// the cube's size. Accepted when every part is a cube; empty when no split works.
std::vector<DetectedBlock> split_touching(const Outline& face, const cv::Rect& roi,
                                          std::size_t colour_index, const FrameMaps& f) {
  std::vector<cv::Point> pts;
  cv::findNonZero(face.own, pts);
  if (pts.size() < 40) return {};
  cv::Mat samples(static_cast<int>(pts.size()), 2, CV_32F);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    samples.at<float>(static_cast<int>(i), 0) = static_cast<float>(pts[i].x);
    samples.at<float>(static_cast<int>(i), 1) = static_cast<float>(pts[i].y);
  }
  for (int kk = 2; kk <= 4; ++kk) {
    if (face.area_mm2 < 0.8 * kk * kSmallArea) break;
    cv::Mat labels, centres;
    cv::theRNG().state = 0x5eed;  // the same split for the same frame
    cv::kmeans(samples, kk, labels,
               cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.1), 3,
               cv::KMEANS_PP_CENTERS, centres);
    std::vector<cv::Point2d> middle;
    for (int part = 0; part < kk; ++part) {
      const cv::Point2d px(double(centres.at<float>(part, 0)) + roi.x,
                           double(centres.at<float>(part, 1)) + roi.y);
      const auto w = f.calibration.pixel_to_plane(px, face.z);
      if (!w) break;
      middle.emplace_back(w->x() * 1e3, w->y() * 1e3);
    }
    if (static_cast<int>(middle.size()) != kk) continue;
    std::vector<int> owner(face.world.size(), 0);
    for (std::size_t i = 0; i < face.world.size(); ++i) {
      double best = 1e18;
      for (int part = 0; part < kk; ++part) {
        const cv::Point2d d = cv::Point2d(face.world[i]) - middle[static_cast<std::size_t>(part)];
        if (d.dot(d) < best) {
          best = d.dot(d);
          owner[i] = part;
        }
      }
    }
    const cv::RotatedRect whole = cv::minAreaRect(face.world);
    const double side_guess = std::clamp(
        std::sqrt(face.area_mm2 / kk), workspace::kSmallBlock * 1e3, workspace::kLargeBlock * 1e3);
    std::vector<DetectedBlock> parts;
    for (int part = 0; part < kk; ++part) {
      Outline mine = face;
      std::vector<cv::Point2f> own;
      mine.hidden = 0;
      for (std::size_t i = 0; i < face.world.size(); ++i) {
        if (owner[i] != part) mine.occluded[i] = 1;
        if (mine.occluded[i] != 0)
          ++mine.hidden;
        else
          own.push_back(face.world[i]);
      }
      if (own.size() < 8) break;
      // Start from a square of the parts' mean size at the part's middle, turned as the
      // whole region (touching blocks are often pushed square to each other); the fit turns
      // it to the part's own sides.
      const cv::RotatedRect start(
          cv::Point2f(middle[static_cast<std::size_t>(part)]),
          cv::Size2f(static_cast<float>(side_guess), static_cast<float>(side_guess)), whole.angle);
      const auto d = judge(mine, start, colour_index, f);
      if (!d) break;
      parts.push_back(*d);
      parts.back().confidence *= 0.8;
    }
    // Every part a top, and at least one a cube (a block touching a distractor of its colour
    // splits into the cube and the distractor, flagged as such).
    if (static_cast<int>(parts.size()) != kk ||
        std::none_of(parts.begin(), parts.end(),
                     [](const DetectedBlock& d) { return !d.distractor; }))
      continue;
    // Refine: each outline point to the part whose square's boundary it is nearest, and the
    // sides fitted again (the middles of k-means lean toward the seam).
    for (int round = 0; round < 2; ++round) {
      for (std::size_t i = 0; i < face.world.size(); ++i) {
        double best = 1e18;
        for (int part = 0; part < kk; ++part) {
          const DetectedBlock& d = parts[static_cast<std::size_t>(part)];
          const double dx = face.world[i].x - d.top_centre.x() * 1e3;
          const double dy = face.world[i].y - d.top_centre.y() * 1e3;
          const double c = std::cos(d.yaw), s = std::sin(d.yaw);
          const double h =
              (d.size == SizeClass::kLarge ? workspace::kLargeBlock : workspace::kSmallBlock) * 5e2;
          const double e =
              std::abs(std::max(std::abs(c * dx + s * dy), std::abs(-s * dx + c * dy)) - h);
          if (e < best) {
            best = e;
            owner[i] = part;
          }
        }
      }
      std::vector<DetectedBlock> refined;
      for (int part = 0; part < kk; ++part) {
        const DetectedBlock& d = parts[static_cast<std::size_t>(part)];
        Outline mine = face;
        mine.hidden = 0;
        for (std::size_t i = 0; i < face.world.size(); ++i) {
          if (owner[i] != part) mine.occluded[i] = 1;
          mine.hidden += mine.occluded[i] != 0 ? 1 : 0;
        }
        const float edge = static_cast<float>(
            (d.size == SizeClass::kLarge ? workspace::kLargeBlock : workspace::kSmallBlock) * 1e3);
        const cv::RotatedRect start(cv::Point2f(static_cast<float>(d.top_centre.x() * 1e3),
                                                static_cast<float>(d.top_centre.y() * 1e3)),
                                    cv::Size2f(edge, edge), static_cast<float>(d.yaw * 180 / kPi));
        const auto r = judge(mine, start, colour_index, f);
        if (!r || r->distractor != d.distractor) break;
        refined.push_back(*r);
        refined.back().confidence *= 0.8;
      }
      if (refined.size() != parts.size()) break;
      parts = std::move(refined);
    }
    return parts;
  }
  return {};
}

}  // namespace

DetectorOptions options_for_board(const workspace::Board& board, DetectorOptions options) {
  for (std::size_t k = 0; k < 3; ++k) options.board_bgr[k] = board.surface_bgr[k];
  options.board_x_min = board.x_min;
  options.board_x_max = board.x_max;
  options.board_y_min = board.y_min;
  options.board_y_max = board.y_max;
  return options;
}

std::string_view to_string(SizeClass s) noexcept {
  return s == SizeClass::kLarge ? "large" : "small";
}

BlockDetector::BlockDetector(DetectorOptions options) : options_(options) {
  for (std::size_t i = 0; i < workspace::kColours.size(); ++i) {
    const auto p = hil::paint_bgr(workspace::kColours[i]);
    paint_hue_[i] = hue_of(cv::Vec3b(p[0], p[1], p[2]));
  }
}

std::optional<workspace::Colour> BlockDetector::classify(const cv::Vec3b& bgr) const {
  cv::Mat px(1, 1, CV_8UC3, cv::Scalar(bgr[0], bgr[1], bgr[2]));
  cv::Mat hsv;
  cv::cvtColor(px, hsv, cv::COLOR_BGR2HSV);
  const cv::Vec3b v = hsv.at<cv::Vec3b>(0, 0);
  if (v[1] < options_.min_saturation || v[2] < options_.min_value) return std::nullopt;
  std::size_t best = 0;
  double best_d = 1e9;
  for (std::size_t i = 0; i < paint_hue_.size(); ++i) {
    const double d = hue_distance(v[0], paint_hue_[i]);
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  if (best_d > options_.max_hue_distance) return std::nullopt;
  return workspace::kColours[best];
}

std::vector<DetectedBlock> BlockDetector::detect(const cv::Mat& colour, const cv::Mat& depth_mm,
                                                 const Calibration& calibration,
                                                 const std::optional<ArmMask>& arm) const {
  if (colour.type() != CV_8UC3 || depth_mm.type() != CV_16UC1 || colour.size() != depth_mm.size())
    throw std::invalid_argument(
        "BlockDetector::detect: need CV_8UC3 colour and CV_16UC1 depth "
        "of the same size");
  const int rows = colour.rows, cols = colour.cols;

  // 1. Colour labels per pixel: 0 none, 1..6 the paints. A lookup over hue, on the frame
  // white-balanced against the board's mat.
  cv::Mat balanced;
  if (options_.white_balance)
    cv::multiply(colour, board_gains(colour, depth_mm, calibration, options_), balanced);
  else
    balanced = colour;
  cv::Mat hsv;
  cv::cvtColor(balanced, hsv, cv::COLOR_BGR2HSV);
  std::array<std::uint8_t, 180> hue_label{};
  for (int h = 0; h < 180; ++h) {
    double best_d = 1e9;
    std::size_t best = 0;
    for (std::size_t i = 0; i < paint_hue_.size(); ++i) {
      const double d = hue_distance(h, paint_hue_[i]);
      if (d < best_d) {
        best_d = d;
        best = i;
      }
    }
    hue_label[static_cast<std::size_t>(h)] =
        best_d <= options_.max_hue_distance ? static_cast<std::uint8_t>(best + 1) : 0;
  }
  cv::Mat label(rows, cols, CV_8UC1, cv::Scalar(0));
  for (int r = 0; r < rows; ++r) {
    const auto* p = hsv.ptr<cv::Vec3b>(r);
    auto* l = label.ptr<std::uint8_t>(r);
    for (int c = 0; c < cols; ++c) {
      if (p[c][1] >= options_.min_saturation && p[c][2] >= options_.min_value)
        l[c] = hue_label[std::min<std::size_t>(p[c][0], 179)];
    }
  }

  // Arm mask: the FK solids' projected hulls.
  cv::Mat arm_mask(rows, cols, CV_8UC1, cv::Scalar(0));
  if (arm && arm->kinematics != nullptr) {
    for (const hil::Solid& s : hil::arm_solids(*arm->kinematics, arm->q, arm->finger_offset)) {
      std::vector<cv::Point> pts;
      const Eigen::Vector3d h = s.half_extents + Eigen::Vector3d::Constant(options_.arm_margin);
      for (int i = 0; i < 8; ++i) {
        const Eigen::Vector3d corner((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(),
                                     (i & 4) ? h.z() : -h.z());
        if (const auto px = calibration.world_to_pixel(s.pose * corner))
          pts.emplace_back(static_cast<int>(std::lround(px->x)),
                           static_cast<int>(std::lround(px->y)));
      }
      if (pts.size() < 3) continue;
      std::vector<cv::Point> hull;
      cv::convexHull(pts, hull);
      cv::fillConvexPoly(arm_mask, hull, cv::Scalar(255));
    }
    label.setTo(cv::Scalar(0), arm_mask);
  }

  // Depth with edge dropouts filled from the nearest surface in a 3x3 neighbourhood.
  cv::Mat dfill = depth_mm.clone();
  dfill.setTo(cv::Scalar(65535), depth_mm == 0);
  cv::Mat dmin;
  cv::erode(dfill, dmin, cv::Mat());

  // 2. World z of every paint pixel (rays undistorted in one batch).
  std::vector<cv::Point> where;
  for (int r = 0; r < rows; ++r) {
    const auto* l = label.ptr<std::uint8_t>(r);
    for (int c = 0; c < cols; ++c)
      if (l[c] != 0) where.emplace_back(c, r);
  }
  const Intrinsics& in = calibration.intrinsics;
  std::vector<cv::Point2d> rays(where.size());
  bool distorted = false;
  for (const double d : in.distortion) distorted = distorted || d != 0.0;
  if (distorted && !where.empty()) {
    std::vector<cv::Point2d> src(where.begin(), where.end());
    cv::undistortPoints(src, rays, cv::Mat(camera_matrix(in)), distortion_mat(in));
  } else {
    for (std::size_t i = 0; i < where.size(); ++i)
      rays[i] = {(where[i].x - in.cx) / in.fx, (where[i].y - in.cy) / in.fy};
  }
  const Eigen::Matrix3d R = calibration.world_from_camera.linear();
  const Eigen::Vector3d t = calibration.world_from_camera.translation();
  cv::Mat height(rows, cols, CV_32FC1, cv::Scalar(-1));
  for (std::size_t i = 0; i < where.size(); ++i) {
    const cv::Point p = where[i];
    std::uint16_t d = depth_mm.at<std::uint16_t>(p);
    if (d == 0) d = dmin.at<std::uint16_t>(p);
    if (d == 0 || d == 65535) {
      label.at<std::uint8_t>(p) = 0;
      continue;
    }
    const double z = R.row(2).dot(Eigen::Vector3d(rays[i].x, rays[i].y, 1)) * d * 1e-3 + t.z();
    if (z < options_.min_height) {
      label.at<std::uint8_t>(p) = 0;
      continue;
    }
    height.at<float>(p) = static_cast<float>(z);
  }

  // 3. Per colour: components, then peel top faces from the highest down.
  const FrameMaps maps{height, arm_mask, balanced, dmin, calibration, options_};
  std::vector<DetectedBlock> out;
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  for (std::size_t ci = 0; ci < workspace::kColours.size(); ++ci) {
    cv::Mat mask = label == static_cast<int>(ci + 1);
    if (cv::countNonZero(mask) < options_.min_pixels) continue;
    cv::Mat comps;
    cv::Mat stats, centroids;
    const int n = cv::connectedComponentsWithStats(mask, comps, stats, centroids, 8, CV_32S);
    for (int k = 1; k < n; ++k) {
      // Work inside the component's bounding box (padded), in its own pixel coordinates.
      const cv::Rect roi =
          cv::Rect(stats.at<int>(k, cv::CC_STAT_LEFT) - 3, stats.at<int>(k, cv::CC_STAT_TOP) - 3,
                   stats.at<int>(k, cv::CC_STAT_WIDTH) + 6,
                   stats.at<int>(k, cv::CC_STAT_HEIGHT) + 6) &
          cv::Rect(0, 0, cols, rows);
      const cv::Mat hR = height(roi);
      cv::Mat remaining = comps(roi) == k;
      for (int iter = 0; iter < 8; ++iter) {
        std::vector<float> zs;
        for (int r = 0; r < roi.height; ++r) {
          const auto* m = remaining.ptr<std::uint8_t>(r);
          const auto* h = hR.ptr<float>(r);
          for (int c = 0; c < roi.width; ++c)
            if (m[c]) zs.push_back(h[c]);
        }
        if (static_cast<int>(zs.size()) < options_.min_pixels) break;
        const auto nth = zs.begin() + static_cast<std::ptrdiff_t>(zs.size() * 9 / 10);
        std::nth_element(zs.begin(), nth, zs.end());
        // The highest layer: its height first from the 90th percentile (a high quantile, so
        // a stack's top wins over the sides and rims below it), then re-centred on the
        // median of the pixels near it, so that the band holds the top's noisy depths
        // evenly on both sides and leaves no holes along its edges.
        double ztop = *nth;
        {
          std::vector<float> near;
          for (const float z : zs)
            if (std::abs(z - ztop) < options_.layer_tolerance) near.push_back(z);
          if (!near.empty()) {
            const auto mid = near.begin() + static_cast<std::ptrdiff_t>(near.size() / 2);
            std::nth_element(near.begin(), mid, near.end());
            ztop = *mid;
          }
        }
        const float lo = static_cast<float>(ztop - options_.layer_tolerance);
        const float hi = static_cast<float>(ztop + options_.layer_tolerance);
        cv::Mat top = remaining & (hR > lo) & (hR < hi);
        cv::Mat below = remaining & (hR <= lo);
        remaining = below;
        // Close the single pixels that the depth noise put outside the band, then open
        // away stray pixels.
        cv::morphologyEx(top, top, cv::MORPH_CLOSE, kernel);
        top &= comps(roi) == k;
        cv::morphologyEx(top, top, cv::MORPH_OPEN, kernel);
        std::vector<std::vector<cv::Point>> contours;
        cv::findContours(top, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
        for (const auto& outline : contours) {
          if (outline.size() < 20) continue;
          for (const Outline& face : outlines_of(filled_within(outline, top), roi, maps)) {
            const std::optional<DetectedBlock> one = judge(face, std::nullopt, ci, maps);
            if ((!one || one->distractor) && face.area_mm2 > 1.6 * kSmallArea) {
              std::vector<DetectedBlock> parts = split_touching(face, roi, ci, maps);
              if (!parts.empty()) {
                out.insert(out.end(), parts.begin(), parts.end());
                continue;
              }
            }
            if (one) out.push_back(*one);
          }
        }
      }
    }
  }
  return out;
}

std::string to_json(const std::vector<DetectedBlock>& blocks) {
  nlohmann::json arr = nlohmann::json::array();
  for (const DetectedBlock& b : blocks) {
    arr.push_back({{"x", b.top_centre.x()},
                   {"y", b.top_centre.y()},
                   {"z", b.top_centre.z()},
                   {"yaw", b.yaw},
                   {"size", std::string(to_string(b.size))},
                   {"edge_mm", b.edge_mm},
                   {"colour", std::string(workspace::to_string(b.colour))},
                   {"level", b.level},
                   {"confidence", b.confidence},
                   {"distractor", b.distractor}});
  }
  return arr.dump();
}

cv::Mat annotate(const cv::Mat& colour, const std::vector<DetectedBlock>& blocks,
                 const Calibration& calibration, const std::vector<TagDetection>& tags) {
  cv::Mat out;
  if (colour.type() == CV_8UC3)
    out = colour.clone();
  else if (colour.type() == CV_8UC1)
    cv::cvtColor(colour, out, cv::COLOR_GRAY2BGR);
  else
    throw std::invalid_argument("annotate: need a CV_8UC3 or CV_8UC1 image");
  const auto to_px = [](const cv::Point2d& p) {
    return cv::Point(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
  };
  const cv::Scalar tag_colour(255, 255, 0), block_colour(255, 255, 255),
      distractor_colour(140, 140, 140), shadow(0, 0, 0);
  for (const TagDetection& t : tags) {
    for (std::size_t i = 0; i < 4; ++i)
      cv::line(out, to_px(t.corners[i]), to_px(t.corners[(i + 1) % 4]), tag_colour, 2, cv::LINE_AA);
    cv::circle(out, to_px(t.corners[0]), 4, tag_colour, cv::FILLED, cv::LINE_AA);
    cv::putText(out, "tag " + std::to_string(t.id), to_px(t.centre) + cv::Point(-22, 5),
                cv::FONT_HERSHEY_SIMPLEX, 0.5, tag_colour, 1, cv::LINE_AA);
  }
  for (std::size_t n = 0; n < blocks.size(); ++n) {
    const DetectedBlock& b = blocks[n];
    const cv::Scalar ink = b.distractor ? distractor_colour : block_colour;
    const double h = b.edge_mm * 0.5e-3, c = std::cos(b.yaw), s = std::sin(b.yaw);
    std::vector<cv::Point> square;
    for (const auto& [u, v] : {std::pair{1, 1}, {-1, 1}, {-1, -1}, {1, -1}}) {
      const Eigen::Vector3d w =
          b.top_centre + Eigen::Vector3d(h * (c * u - s * v), h * (s * u + c * v), 0);
      if (const auto px = calibration.world_to_pixel(w)) square.push_back(to_px(*px));
    }
    const auto centre = calibration.world_to_pixel(b.top_centre);
    if (square.size() != 4 || !centre) continue;
    cv::polylines(out, square, true, shadow, 3, cv::LINE_AA);
    cv::polylines(out, square, true, ink, 1, cv::LINE_AA);
    if (b.distractor) {
      cv::line(out, square[0], square[2], ink, 1, cv::LINE_AA);
      cv::line(out, square[1], square[3], ink, 1, cv::LINE_AA);
    }
    const cv::Point cp = to_px(*centre);
    cv::drawMarker(out, cp, ink, cv::MARKER_CROSS, 8, 1, cv::LINE_AA);
    char conf[16];
    std::snprintf(conf, sizeof conf, "%.2f", b.confidence);
    const std::string label = std::to_string(n) + " " +
                              std::string(workspace::to_string(b.colour)) + " " +
                              std::string(b.distractor ? "other" : to_string(b.size)) + " L" +
                              std::to_string(b.level) + " " + conf;
    const cv::Point at = cp + cv::Point(18, -18);
    cv::putText(out, label, at, cv::FONT_HERSHEY_SIMPLEX, 0.45, shadow, 3, cv::LINE_AA);
    cv::putText(out, label, at, cv::FONT_HERSHEY_SIMPLEX, 0.45, ink, 1, cv::LINE_AA);
  }
  return out;
}

}  // namespace armlab::host::vision
