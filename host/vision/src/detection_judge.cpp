// The block detector's judgement of a face: a top's measures, cube or distractor, and the
// split of touching blocks of one colour (see detection_parts.hpp).
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "detection_parts.hpp"

namespace armlab::host::vision::detail {
namespace {

// Folds an angle into [-pi/4, pi/4).
double fold_quarter(double a) {
  const double q = kPi / 2;
  a = std::fmod(a + kPi / 4, q);
  if (a < 0) a += q;
  return a - kPi / 4;
}

// A top's sides and what they give: the edge, the size class and the centre.
struct TopMeasure {
  SideFit fit;
  bool u_pair = false, v_pair = false;  // both sides of a pair seen
  double edge_u = 0, edge_v = 0;        // [mm] between the sides of each pair
  double edge = 0;                      // [mm] the measured edge
  workspace::BlockSize size = workspace::BlockSize::kSmall;
  double size_mm = 0;                                // [mm] the class's edge
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // [m] world, of the top face
};

// The sides fitted to the visible outline (a side counts when enough of it is seen: a third
// of a small cube's edge); nullopt when the sides collapse onto each other (no top).
std::optional<TopMeasure> measure_top(const Outline& face, const cv::RotatedRect& rect,
                                      bool partial) {
  TopMeasure m;
  m.fit = fit_sides(face.world, face.occluded, rect);
  const SideFit& fit = m.fit;
  std::array<bool, 4> seen{};
  for (std::size_t sd = 0; sd < 4; ++sd)
    seen[sd] = fit.inliers[sd] >= 5 && fit.span[sd] >= workspace::kSmallBlock * 1e3 / 3;
  m.u_pair = seen[0] && seen[2];
  m.v_pair = seen[1] && seen[3];
  m.edge_u = fit.offset[0] - fit.offset[2];
  m.edge_v = fit.offset[1] - fit.offset[3];
  const double a = std::max(rect.size.width, rect.size.height);
  if (m.u_pair && m.v_pair)
    m.edge = (m.edge_u + m.edge_v) / 2;
  else if (m.u_pair)
    m.edge = m.edge_u;
  else if (m.v_pair)
    m.edge = m.edge_v;
  else
    m.edge = a;  // no side pair seen whole: the visible extent, a lower bound
  if (m.edge < 12.0) return std::nullopt;
  const double mid_size = (workspace::kSmallBlock + workspace::kLargeBlock) / 2 * 1e3;
  m.size = std::max(m.edge, partial ? a : 0.0) > mid_size ? workspace::BlockSize::kLarge
                                                          : workspace::BlockSize::kSmall;
  m.size_mm = workspace::edge_of(m.size) * 1e3;
  // Centre from opposite sides; from one side and the class's edge when the other is hidden.
  const auto centre_of = [&](std::size_t pos, std::size_t neg, bool pair) {
    if (pair) return (fit.offset[pos] + fit.offset[neg]) / 2;
    if (seen[pos] && !seen[neg]) return fit.offset[pos] - m.size_mm / 2;
    if (seen[neg] && !seen[pos]) return fit.offset[neg] + m.size_mm / 2;
    return (fit.offset[pos] + fit.offset[neg]) / 2;
  };
  const double cu = centre_of(0, 2, m.u_pair), cv_ = centre_of(1, 3, m.v_pair);
  const double c0 = std::cos(fit.theta), s0 = std::sin(fit.theta);
  m.centre = Eigen::Vector3d((fit.centre.x + c0 * cu - s0 * cv_) * 1e-3,
                             (fit.centre.y + s0 * cu + c0 * cv_) * 1e-3, face.z);
  return m;
}

// Covered: the middle of the top is under something higher that stands over the top's own
// square (a block on it, the arm above it). Something higher in front of it, nearer the
// camera, is seen at points off the square: the top is only partly hidden and stays.
bool covered(const TopMeasure& m, double face_z, const FrameMaps& f) {
  const auto px = f.calibration.world_to_pixel(m.centre);
  if (!px) return false;
  const double c0 = std::cos(m.fit.theta), s0 = std::sin(m.fit.theta);
  const double cx = m.centre.x() * 1e3, cy = m.centre.y() * 1e3;
  int over = 0, total = 0;
  const int u0 = static_cast<int>(std::lround(px->x)), v0 = static_cast<int>(std::lround(px->y));
  const double reach = m.size_mm / 2 + 3.0;  // [mm]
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
      if (w.z() <= face_z + f.options.layer_tolerance) continue;
      const double dx = w.x() * 1e3 - cx, dy = w.y() * 1e3 - cy;
      if (std::abs(c0 * dx + s0 * dy) < reach && std::abs(-s0 * dx + c0 * dy) < reach) ++over;
    }
  return total > 0 && 2 * over > total;
}

// [-pi/2, pi/2)
double fold_half(double a) {
  a = std::fmod(a + kPi / 2, kPi);
  if (a < 0) a += kPi;
  return a - kPi / 2;
}

// A distractor's shape and pose from its top's outline (detection.hpp, step 7).
void measure_shape(const Outline& face, double fill, double aspect, DetectedBlock& blk) {
  using workspace::Shape;
  const bool oblong = aspect > 1.5, round = fill < 0.89;
  blk.shape = oblong ? (round ? Shape::kSemicircle : Shape::kArch) : Shape::kCylinder;
  const cv::RotatedRect rect = cv::minAreaRect(face.world);
  std::array<cv::Point2f, 4> c;
  rect.points(c.data());
  cv::Point2d along = cv::Point2d(c[1] - c[0]), side = cv::Point2d(c[2] - c[1]);
  if (std::hypot(side.x, side.y) > std::hypot(along.x, along.y)) std::swap(along, side);
  const double length = std::hypot(along.x, along.y), width = std::hypot(side.x, side.y);
  double yaw = blk.shape == Shape::kCylinder ? 0.0 : fold_half(std::atan2(along.y, along.x));
  if (blk.shape == Shape::kSemicircle) {
    // The outline's points within 2 mm of each long side: the flat face's runs the length.
    const cv::Point2d n(-std::sin(yaw), std::cos(yaw));
    int plus = 0, minus = 0;
    for (std::size_t i = 0; i < face.world.size(); ++i) {
      if (face.occluded[i] != 0) continue;
      const cv::Point2d d = cv::Point2d(face.world[i]) - cv::Point2d(rect.center);
      const double v = d.dot(n);
      plus += v > width / 2 - 2.0 ? 1 : 0;
      minus += v < -width / 2 + 2.0 ? 1 : 0;
    }
    if (plus > minus) yaw += kPi;  // the flat face on the +y side: the curve toward -y
    if (yaw >= kPi) yaw -= 2 * kPi;
  }
  blk.yaw = yaw;
  blk.edge_mm = length;
  const double mid_size = (workspace::kSmallBlock + workspace::kLargeBlock) / 2 * 1e3;
  blk.size = length > mid_size ? workspace::BlockSize::kLarge : workspace::BlockSize::kSmall;
  blk.top_centre = Eigen::Vector3d(rect.center.x * 1e-3, rect.center.y * 1e-3, face.z);
  blk.level = stack_level(face.z, length * 1e-3);
}

// A distractor told from its top's outline alone (its sides fit no square).
DetectedBlock oblong_distractor(const Outline& face, double fill, double aspect,
                                std::size_t colour_index) {
  DetectedBlock blk;
  blk.colour = workspace::kColours[colour_index];
  blk.pixels = face.pixels;
  blk.fill = fill;
  blk.aspect = aspect;
  blk.distractor = true;
  blk.confidence = 0.5;
  measure_shape(face, fill, aspect, blk);
  return blk;
}

}  // namespace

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
  const std::optional<TopMeasure> m = measure_top(face, rect, partial);
  // A small oblong top in full view whose sides collapse onto each other (a 25 mm
  // semicircle's half disk, 12.5 mm wide: the curve pulls its far side in) is no cube's.
  if (!m && !partial && aspect > 1.5) return oblong_distractor(face, fill, aspect, colour_index);
  if (!m || covered(*m, face.z, f)) return std::nullopt;

  DetectedBlock blk;
  blk.top_centre = m->centre;
  blk.yaw = fold_quarter(m->fit.theta);
  blk.edge_mm = m->edge;
  blk.size = m->size;
  blk.colour = workspace::kColours[colour_index];
  blk.level = stack_level(face.z, m->size_mm * 1e-3);
  blk.pixels = face.pixels;
  blk.fill = fill;
  blk.aspect = aspect;
  blk.fit_rms_mm = m->fit.rms;
  blk.outline_fit = m->fit.inlier_share;
  blk.occluded = partial;
  // Not a cube: a round or oblong top in full view, sides that do not fit straight lines, two
  // measured edges that disagree, or an edge that is neither cube's.
  const bool pair = m->u_pair || m->v_pair;
  const double edge_aspect =
      m->u_pair && m->v_pair
          ? std::max(m->edge_u, m->edge_v) / std::max(1e-9, std::min(m->edge_u, m->edge_v))
          : 1.0;
  const double size_err = std::abs(m->edge - m->size_mm) / m->size_mm;
  blk.distractor = m->fit.rms > o.max_side_rms || edge_aspect > o.max_aspect ||
                   (pair && size_err > o.max_edge_error) ||
                   (!partial && (fill < o.min_fill || aspect > o.max_aspect));
  if (blk.distractor) measure_shape(face, fill, aspect, blk);
  const double height_err =
      std::abs(face.z - m->size_mm * 1e-3 * (blk.level + 1)) / (m->size_mm * 1e-3);
  blk.confidence = std::clamp(1.0 - 2 * (partial ? 0.0 : size_err) - (partial ? 0.2 : 0.0) -
                                  (partial ? 0.0 : std::abs(1 - fill)) - (edge_aspect - 1) -
                                  0.5 * std::min(height_err, 0.5) - 0.2 * m->fit.rms,
                              0.0, 1.0);
  return blk;
}

namespace {

// Each outline point's part: the nearest of the parts' middles [mm].
std::vector<int> nearest_middle(const Outline& face, const std::vector<cv::Point2d>& middle) {
  std::vector<int> owner(face.world.size(), 0);
  for (std::size_t i = 0; i < face.world.size(); ++i) {
    double best = 1e18;
    for (std::size_t part = 0; part < middle.size(); ++part) {
      const cv::Point2d d = cv::Point2d(face.world[i]) - middle[part];
      if (d.dot(d) < best) {
        best = d.dot(d);
        owner[i] = static_cast<int>(part);
      }
    }
  }
  return owner;
}

// Each outline point's part: the one whose square's boundary it is nearest.
std::vector<int> nearest_square(const Outline& face, const std::vector<DetectedBlock>& parts) {
  std::vector<int> owner(face.world.size(), 0);
  for (std::size_t i = 0; i < face.world.size(); ++i) {
    double best = 1e18;
    for (std::size_t part = 0; part < parts.size(); ++part) {
      const DetectedBlock& d = parts[part];
      const double dx = face.world[i].x - d.top_centre.x() * 1e3;
      const double dy = face.world[i].y - d.top_centre.y() * 1e3;
      const double c = std::cos(d.yaw), s = std::sin(d.yaw);
      const double h = workspace::edge_of(d.size) * 5e2;
      const double e =
          std::abs(std::max(std::abs(c * dx + s * dy), std::abs(-s * dx + c * dy)) - h);
      if (e < best) {
        best = e;
        owner[i] = static_cast<int>(part);
      }
    }
  }
  return owner;
}

// The face with the points of other parts than `part` counted as occluded.
Outline own_part(const Outline& face, const std::vector<int>& owner, int part) {
  Outline mine = face;
  mine.hidden = 0;
  for (std::size_t i = 0; i < face.world.size(); ++i) {
    if (owner[i] != part) mine.occluded[i] = 1;
    mine.hidden += mine.occluded[i] != 0 ? 1 : 0;
  }
  return mine;
}

// The middles [mm] of `kk` parts of the face: k-means on its pixels, seeded for the same split
// of the same frame; empty when one is off the face's plane.
std::vector<cv::Point2d> kmeans_middles(const Outline& face, const cv::Mat& samples,
                                        const cv::Rect& roi, int kk, const FrameMaps& f) {
  cv::Mat labels, centres;
  cv::theRNG().state = 0x5eed;
  cv::kmeans(samples, kk, labels,
             cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.1), 3,
             cv::KMEANS_PP_CENTERS, centres);
  std::vector<cv::Point2d> middle;
  for (int part = 0; part < kk; ++part) {
    const cv::Point2d px(double(centres.at<float>(part, 0)) + roi.x,
                         double(centres.at<float>(part, 1)) + roi.y);
    const auto w = f.calibration.pixel_to_plane(px, face.z);
    if (!w) return {};
    middle.emplace_back(w->x() * 1e3, w->y() * 1e3);
  }
  return middle;
}

// The parts at the k-means middles: each a square of the parts' mean size at its middle,
// turned as the whole region (touching blocks are often pushed square to each other), fitted
// to its own points. Empty unless every part is a top.
std::vector<DetectedBlock> parts_at(const Outline& face, const std::vector<cv::Point2d>& middle,
                                    std::size_t colour_index, const FrameMaps& f) {
  const int kk = static_cast<int>(middle.size());
  const std::vector<int> owner = nearest_middle(face, middle);
  const cv::RotatedRect whole = cv::minAreaRect(face.world);
  const double side_guess = std::clamp(std::sqrt(face.area_mm2 / kk), workspace::kSmallBlock * 1e3,
                                       workspace::kLargeBlock * 1e3);
  std::vector<DetectedBlock> parts;
  for (int part = 0; part < kk; ++part) {
    const Outline mine = own_part(face, owner, part);
    if (mine.world.size() - static_cast<std::size_t>(mine.hidden) < 8) return {};
    const cv::RotatedRect start(
        cv::Point2f(middle[static_cast<std::size_t>(part)]),
        cv::Size2f(static_cast<float>(side_guess), static_cast<float>(side_guess)), whole.angle);
    const auto d = judge(mine, start, colour_index, f);
    if (!d) return {};
    parts.push_back(*d);
    parts.back().confidence *= 0.8;
  }
  return parts;
}

// Refines the parts: each outline point to the part whose square's boundary it is nearest,
// and the sides fitted again (the middles of k-means lean toward the seam); twice, or until a
// part is no longer a top or changes kind.
std::vector<DetectedBlock> refine_parts(const Outline& face, std::vector<DetectedBlock> parts,
                                        std::size_t colour_index, const FrameMaps& f) {
  for (int round = 0; round < 2; ++round) {
    const std::vector<int> owner = nearest_square(face, parts);
    std::vector<DetectedBlock> refined;
    for (std::size_t part = 0; part < parts.size(); ++part) {
      const DetectedBlock& d = parts[part];
      const Outline mine = own_part(face, owner, static_cast<int>(part));
      const float edge = static_cast<float>(workspace::edge_of(d.size) * 1e3);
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

// Two small cubes whose region has a bar's footprint and no seam between them: one bar.
bool is_bar(const Outline& face, const std::vector<DetectedBlock>& parts, const FrameMaps& f) {
  const auto small_cube = [](const DetectedBlock& d) {
    return !d.distractor && d.size == workspace::BlockSize::kSmall;
  };
  if (parts.size() != 2 || !small_cube(parts[0]) || !small_cube(parts[1]) || !bar_footprint(face))
    return false;
  const SeamSeen seam = seam_between(parts[0], parts[1], face.z, f);
  return !seam.seen();
}

}  // namespace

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
    const std::vector<cv::Point2d> middle = kmeans_middles(face, samples, roi, kk, f);
    if (static_cast<int>(middle.size()) != kk) continue;
    std::vector<DetectedBlock> parts = parts_at(face, middle, colour_index, f);
    // Every part a top, and at least one a cube (a block touching a distractor of its colour
    // splits into the cube and the distractor, flagged as such).
    if (static_cast<int>(parts.size()) != kk ||
        std::none_of(parts.begin(), parts.end(),
                     [](const DetectedBlock& d) { return !d.distractor; }))
      continue;
    parts = refine_parts(face, std::move(parts), colour_index, f);
    if (kk == 2 && is_bar(face, parts, f)) return {};
    return parts;
  }
  return {};
}

}  // namespace armlab::host::vision::detail

namespace armlab::host::vision {

int stack_level(double top_height, double size) {
  // Up to kMixedStackLevels, any mix of 25 and 38 mm cubes no smaller than the top (the
  // contests stack larger lower); above it only cubes of the top's size: there the sums of
  // mixed sizes lie within a millimetre or two of each other (14 small and 2 large come to
  // 376 mm, 15 small to 375 mm), closer than the depth can tell, and the only tall stacks a
  // contest builds are one size (to the sky).
  const double below = top_height - size;
  int best = 0;
  double best_err = std::abs(below);
  for (int n = 1; n <= kMixedStackLevels; ++n) {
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
  if (best < kMixedStackLevels || size <= 0) return best;
  const int same = static_cast<int>(std::lround(below / size));
  return std::abs(below - same * size) < best_err - 1e-4 ? same : best;
}

}  // namespace armlab::host::vision
