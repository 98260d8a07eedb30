// Block detection: see detection.hpp for the method. This file holds the frame-wide steps
// (white balance, colour labels, the arm mask, heights, the peeling of layers); the per-face
// steps are in detection_outline.cpp, detection_sides.cpp and detection_judge.cpp.
#include "armlab/host/vision/detection.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "armlab/common/arm_solids.hpp"
#include "detection_parts.hpp"

namespace armlab::host::vision {
using namespace detail;

namespace {

// Per-channel gains (B, G, R) of the white balance (see white_balanced). Samples every 8th
// pixel; the median per channel ignores grid lines, tags and blocks. Gains of 1 when fewer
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

// Colour labels per pixel of the balanced frame: 0 none, 1..6 the colours in kColours order.
// A lookup over OpenCV's 8-bit hue (0..180, 2 degrees a unit).
cv::Mat colour_labels(const cv::Mat& balanced, const ColourModel& model) {
  cv::Mat hsv;
  cv::cvtColor(balanced, hsv, cv::COLOR_BGR2HSV);
  std::array<std::uint8_t, 180> hue_label{};
  for (int h = 0; h < 180; ++h) {
    const std::optional<workspace::Colour> c = model.colour_of_hue(2.0 * h);
    hue_label[static_cast<std::size_t>(h)] = c ? static_cast<std::uint8_t>(int(*c) + 1) : 0;
  }
  cv::Mat label(balanced.rows, balanced.cols, CV_8UC1, cv::Scalar(0));
  for (int r = 0; r < balanced.rows; ++r) {
    const auto* p = hsv.ptr<cv::Vec3b>(r);
    auto* l = label.ptr<std::uint8_t>(r);
    for (int c = 0; c < balanced.cols; ++c) {
      if (p[c][1] >= model.min_saturation && p[c][2] >= model.min_value)
        l[c] = hue_label[std::min<std::size_t>(p[c][0], 179)];
    }
  }
  return label;
}

// The arm's FK solids (each grown by `margin` [m]) as their projected hulls.
cv::Mat arm_mask_of(const ArmMask& arm, const Calibration& calibration, cv::Size size,
                    double margin) {
  cv::Mat mask(size, CV_8UC1, cv::Scalar(0));
  for (const kin::Solid& s : kin::arm_solids(*arm.kinematics, arm.q, arm.finger_offset)) {
    std::vector<cv::Point> pts;
    const Eigen::Vector3d h = s.half_extents + Eigen::Vector3d::Constant(margin);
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
    cv::fillConvexPoly(mask, hull, cv::Scalar(255));
  }
  return mask;
}

// World z [m] of every labelled pixel (rays undistorted in one batch), -1 elsewhere; pixels
// without depth (also in `near_depth`) or lower than min_height lose their label.
cv::Mat heights_of(cv::Mat& label, const cv::Mat& depth_mm, const cv::Mat& near_depth,
                   const Calibration& calibration, double min_height) {
  std::vector<cv::Point> where;
  cv::findNonZero(label, where);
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
  cv::Mat height(label.size(), CV_32FC1, cv::Scalar(-1));
  for (std::size_t i = 0; i < where.size(); ++i) {
    const cv::Point p = where[i];
    std::uint16_t d = depth_mm.at<std::uint16_t>(p);
    if (d == 0) d = near_depth.at<std::uint16_t>(p);
    if (d == 0 || d == 65535) {
      label.at<std::uint8_t>(p) = 0;
      continue;
    }
    const double z = R.row(2).dot(Eigen::Vector3d(rays[i].x, rays[i].y, 1)) * d * 1e-3 + t.z();
    if (z < min_height) {
      label.at<std::uint8_t>(p) = 0;
      continue;
    }
    height.at<float>(p) = static_cast<float>(z);
  }
  return height;
}

// The height [m] of the highest layer among `remaining`'s pixels: first the 90th percentile
// (a high quantile, so a stack's top wins over the sides and rims below it), then re-centred
// on the median of the pixels near it, so that the band holds the top's noisy depths evenly
// on both sides and leaves no holes along its edges. nullopt when fewer than min_pixels.
std::optional<double> top_layer_height(const cv::Mat& remaining, const cv::Mat& height,
                                       const DetectorOptions& o) {
  std::vector<float> zs;
  for (int r = 0; r < remaining.rows; ++r) {
    const auto* m = remaining.ptr<std::uint8_t>(r);
    const auto* h = height.ptr<float>(r);
    for (int c = 0; c < remaining.cols; ++c)
      if (m[c]) zs.push_back(h[c]);
  }
  if (static_cast<int>(zs.size()) < o.min_pixels) return std::nullopt;
  const auto nth = zs.begin() + static_cast<std::ptrdiff_t>(zs.size() * 9 / 10);
  std::nth_element(zs.begin(), nth, zs.end());
  double ztop = *nth;
  std::vector<float> near;
  for (const float z : zs)
    if (std::abs(z - ztop) < o.layer_tolerance) near.push_back(z);
  if (!near.empty()) {
    const auto mid = near.begin() + static_cast<std::ptrdiff_t>(near.size() / 2);
    std::nth_element(near.begin(), mid, near.end());
    ztop = *mid;
  }
  return ztop;
}

// The blocks of the faces in one layer's mask (ROI coordinates): each face judged, and one
// that is no cube but big enough for two split into touching cubes.
void blocks_of_layer(const cv::Mat& top, const cv::Rect& roi, std::size_t colour_index,
                     const FrameMaps& maps, std::vector<DetectedBlock>& out) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(top, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  for (const auto& outline : contours) {
    if (outline.size() < 20) continue;
    for (const Outline& face : outlines_of(filled_within(outline, top), roi, maps)) {
      const std::optional<DetectedBlock> one = judge(face, std::nullopt, colour_index, maps);
      if ((!one || one->distractor) && face.area_mm2 > 1.6 * kSmallArea) {
        std::vector<DetectedBlock> parts = split_touching(face, roi, colour_index, maps);
        if (!parts.empty()) {
          out.insert(out.end(), parts.begin(), parts.end());
          continue;
        }
      }
      if (one) out.push_back(*one);
    }
  }
}

// One connected component of one colour (`comp` non-zero on it, ROI coordinates): top faces
// peeled from the highest layer down.
void peel_component(const cv::Mat& comp, const cv::Rect& roi, std::size_t colour_index,
                    const FrameMaps& maps, std::vector<DetectedBlock>& out) {
  const DetectorOptions& o = maps.options;
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  const cv::Mat hR = maps.height(roi);
  cv::Mat remaining = comp.clone();
  for (int iter = 0; iter < 8; ++iter) {
    const std::optional<double> ztop = top_layer_height(remaining, hR, o);
    if (!ztop) break;
    const float lo = static_cast<float>(*ztop - o.layer_tolerance);
    const float hi = static_cast<float>(*ztop + o.layer_tolerance);
    cv::Mat top = remaining & (hR > lo) & (hR < hi);
    cv::Mat below = remaining & (hR <= lo);
    remaining = below;
    // Close the single pixels that the depth noise put outside the band, then open away
    // stray pixels.
    cv::morphologyEx(top, top, cv::MORPH_CLOSE, kernel);
    top &= comp;
    cv::morphologyEx(top, top, cv::MORPH_OPEN, kernel);
    blocks_of_layer(top, roi, colour_index, maps, out);
  }
}

// The first 2 x 2 block (rows 2i, 2i + 1, columns 2j, 2j + 1 of the frame) in raster order that
// `mask` (non-zero pixels, frame coordinates offset by `roi`) touches, as i * width + j: the
// order in which block-based labelling (OpenCV's default for 8-connectivity) numbers the
// components.
long long first_block(const cv::Mat& mask, const cv::Rect& roi, int width) {
  long long best = -1;
  for (int r = 0; r < mask.rows; ++r) {
    const long long block_row = (r + roi.y) / 2;
    if (best >= 0 && block_row * width > best) break;
    const auto* m = mask.ptr<std::uint8_t>(r);
    for (int c = 0; c < mask.cols; ++c) {
      if (m[c] == 0) continue;
      const long long key = block_row * width + (c + roi.x) / 2;
      if (best < 0 || key < best) best = key;
      break;
    }
  }
  return best;
}

// One connected component of one colour: its pixels (non-zero) in its bounding box padded
// by 3 px and clipped to the frame, and its place in the order of a per-colour labelling of
// the whole frame (colour, then the first 2 x 2 block of the raster scan that it touches).
struct ColourComponent {
  std::size_t colour = 0;  // index into workspace::kColours
  long long order = 0;     // (block row * frame width + block column) of the first block
  cv::Rect roi;
  cv::Mat mask;
};

// The components of each colour with at least `min_pixels` pixels (smaller ones hold no top
// face), ordered as connected components over each colour's mask of the whole frame would
// give them. One labelling of the paint pixels of any colour, then each colour inside each of
// its components' boxes only: a colour's component lies within one component of all paint,
// and the frame-wide labelling of every colour apart costs six passes over the frame.
std::vector<ColourComponent> colour_components(const cv::Mat& label, int min_pixels) {
  const cv::Rect frame(0, 0, label.cols, label.rows);
  const auto padded = [&](const cv::Mat& stats, int k, cv::Point shift) {
    return cv::Rect(stats.at<int>(k, cv::CC_STAT_LEFT) + shift.x - 3,
                    stats.at<int>(k, cv::CC_STAT_TOP) + shift.y - 3,
                    stats.at<int>(k, cv::CC_STAT_WIDTH) + 6,
                    stats.at<int>(k, cv::CC_STAT_HEIGHT) + 6) &
           frame;
  };
  std::vector<ColourComponent> out;
  cv::Mat comps, stats, centroids;
  const int n = cv::connectedComponentsWithStats(label != 0, comps, stats, centroids, 8, CV_32S);
  for (int k = 1; k < n; ++k) {
    if (stats.at<int>(k, cv::CC_STAT_AREA) < min_pixels) continue;
    const cv::Rect box = padded(stats, k, {0, 0});
    const cv::Mat mine = comps(box) == k;
    for (std::size_t ci = 0; ci < workspace::kColours.size(); ++ci) {
      const cv::Mat mask = (label(box) == static_cast<int>(ci + 1)) & mine;
      cv::Mat sub, sub_stats, sub_centroids;
      const int m =
          cv::connectedComponentsWithStats(mask, sub, sub_stats, sub_centroids, 8, CV_32S);
      for (int j = 1; j < m; ++j) {
        if (sub_stats.at<int>(j, cv::CC_STAT_AREA) < min_pixels) continue;
        ColourComponent c;
        c.colour = ci;
        c.roi = padded(sub_stats, j, box.tl());
        c.mask = sub(c.roi - box.tl()) == j;
        c.order = first_block(c.mask, c.roi, label.cols);
        out.push_back(std::move(c));
      }
    }
  }
  std::sort(out.begin(), out.end(), [](const ColourComponent& a, const ColourComponent& b) {
    return a.colour != b.colour ? a.colour < b.colour : a.order < b.order;
  });
  return out;
}

}  // namespace

DetectorOptions detector_options(const ColourModel& colours, const workspace::Board& board,
                                 DetectorOptions options) {
  options.colours = colours;
  for (std::size_t k = 0; k < 3; ++k) options.board_bgr[k] = board.surface_bgr[k];
  options.board_x_min = board.x_min;
  options.board_x_max = board.x_max;
  options.board_y_min = board.y_min;
  options.board_y_max = board.y_max;
  return options;
}

cv::Mat white_balanced(const cv::Mat& colour, const cv::Mat& depth_mm,
                       const Calibration& calibration, const DetectorOptions& options) {
  // A per-channel lookup table of what cv::multiply by the gains gives (the product rounded
  // and saturated), at a fraction of its cost per pixel.
  const cv::Scalar gains = board_gains(colour, depth_mm, calibration, options);
  cv::Mat table(1, 256, CV_8UC3);
  for (int v = 0; v < 256; ++v)
    for (int k = 0; k < 3; ++k)
      table.at<cv::Vec3b>(0, v)[k] = cv::saturate_cast<std::uint8_t>(v * gains[k]);
  cv::Mat balanced;
  cv::LUT(colour, table, balanced);
  return balanced;
}

BlockDetector::BlockDetector(DetectorOptions options) : options_(std::move(options)) {
  for (const workspace::Colour c : workspace::kColours)
    if (!(options_.colours[c].tolerance > 0))
      throw std::invalid_argument(
          "BlockDetector: colour model: " + std::string(workspace::to_string(c)) + "'s tolerance " +
          std::to_string(options_.colours[c].tolerance) +
          " deg is not above 0: build the options from a loaded model (load_colour_model, "
          "config/vision.yaml)");
}

std::optional<workspace::Colour> BlockDetector::classify(const cv::Vec3b& bgr) const {
  cv::Mat px(1, 1, CV_8UC3, cv::Scalar(bgr[0], bgr[1], bgr[2]));
  cv::Mat hsv;
  cv::cvtColor(px, hsv, cv::COLOR_BGR2HSV);
  const cv::Vec3b v = hsv.at<cv::Vec3b>(0, 0);
  const ColourModel& m = options_.colours;
  if (v[1] < m.min_saturation || v[2] < m.min_value) return std::nullopt;
  return m.colour_of_hue(2.0 * v[0]);
}

std::vector<DetectedBlock> BlockDetector::detect(const cv::Mat& colour, const cv::Mat& depth_mm,
                                                 const Calibration& calibration,
                                                 const std::optional<ArmMask>& arm) const {
  if (colour.type() != CV_8UC3 || depth_mm.type() != CV_16UC1 || colour.size() != depth_mm.size())
    throw std::invalid_argument(
        "BlockDetector::detect: need CV_8UC3 colour and CV_16UC1 depth "
        "of the same size");
  // 1. Colour labels on the frame white-balanced against the board's mat.
  const cv::Mat balanced =
      options_.white_balance ? white_balanced(colour, depth_mm, calibration, options_) : colour;
  cv::Mat label = colour_labels(balanced, options_.colours);
  cv::Mat arm_mask(colour.size(), CV_8UC1, cv::Scalar(0));
  if (arm && arm->kinematics != nullptr) {
    arm_mask = arm_mask_of(*arm, calibration, colour.size(), options_.arm_margin);
    label.setTo(cv::Scalar(0), arm_mask);
  }
  // Depth with edge dropouts filled from the nearest surface in a 3x3 neighbourhood.
  cv::Mat dfill = depth_mm.clone();
  dfill.setTo(cv::Scalar(65535), depth_mm == 0);
  cv::Mat dmin;
  cv::erode(dfill, dmin, cv::Mat());
  // 2. World z of every paint pixel.
  const cv::Mat height = heights_of(label, depth_mm, dmin, calibration, options_.min_height);

  // 3. Per colour: components, then peel top faces from the highest down, each inside the
  // component's bounding box (padded), in its own pixel coordinates.
  const FrameMaps maps{height, arm_mask, balanced, dmin, calibration, options_};
  std::vector<ColourComponent> parts = colour_components(label, options_.min_pixels);
  std::vector<DetectedBlock> out;
  for (ColourComponent& part : parts) peel_component(part.mask, part.roi, part.colour, maps, out);
  return out;
}

}  // namespace armlab::host::vision
