// Learning the detector's colour model from pixels of known colour (see colour_model.hpp).
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "armlab/common/error.hpp"
#include "armlab/host/vision/colour_model.hpp"

namespace armlab::host::vision {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The hues [deg] of the pixels that pass the model's saturation and value thresholds.
std::vector<double> chromatic_hues(const std::vector<cv::Vec3b>& bgr, const ColourModel& base) {
  std::vector<double> hues;
  if (bgr.empty()) return hues;
  const cv::Mat px(1, static_cast<int>(bgr.size()), CV_8UC3, const_cast<cv::Vec3b*>(bgr.data()));
  cv::Mat hsv;
  cv::cvtColor(px, hsv, cv::COLOR_BGR2HSV);
  hues.reserve(bgr.size());
  for (int i = 0; i < hsv.cols; ++i) {
    const cv::Vec3b v = hsv.at<cv::Vec3b>(0, i);
    if (v[1] >= base.min_saturation && v[2] >= base.min_value) hues.push_back(2.0 * v[0]);
  }
  return hues;
}

// Circular mean [deg] in [0, 360).
double mean_hue(const std::vector<double>& hues) {
  double s = 0, c = 0;
  for (const double h : hues) {
    s += std::sin(h * kPi / 180);
    c += std::cos(h * kPi / 180);
  }
  double m = std::atan2(s, c) * 180 / kPi;
  if (m < 0) m += 360;
  return m >= 360 ? 0 : m;
}

}  // namespace

LearntModel learn_colour_model(const std::vector<ColourSamples>& samples, const ColourModel& base,
                               const LearnOptions& options) {
  LearntModel out;
  out.model = base;
  for (const workspace::Colour colour : workspace::kColours) {
    std::vector<cv::Vec3b> pooled;
    for (const ColourSamples& s : samples)
      if (s.colour == colour) pooled.insert(pooled.end(), s.bgr.begin(), s.bgr.end());
    const std::vector<double> hues = chromatic_hues(pooled, base);
    if (hues.size() < std::max<std::size_t>(options.min_samples, 1)) {
      out.kept.push_back(colour);
      continue;
    }
    LearntColour l;
    l.colour = colour;
    l.samples = pooled.size();
    l.chromatic = hues.size();
    l.learnt.hue = mean_hue(hues);
    std::vector<double> dev;
    dev.reserve(hues.size());
    for (const double h : hues) dev.push_back(hue_distance_deg(h, l.learnt.hue));
    const auto q = dev.begin() + static_cast<std::ptrdiff_t>(std::min(
                                     dev.size() - 1, static_cast<std::size_t>(std::floor(
                                                         options.coverage * double(dev.size())))));
    std::nth_element(dev.begin(), q, dev.end());
    l.deviation = *q;
    l.learnt.tolerance = std::clamp(options.margin * l.deviation + options.slack,
                                    options.min_tolerance, options.max_tolerance);
    out.model[colour] = l.learnt;
    out.learnt.push_back(l);
  }
  return out;
}

std::vector<ColourSamples> top_face_samples(const cv::Mat& balanced, const cv::Mat& depth_mm,
                                            const Calibration& calibration,
                                            const std::vector<KnownBlock>& blocks, double inset) {
  if (balanced.type() != CV_8UC3 || depth_mm.type() != CV_16UC1 ||
      balanced.size() != depth_mm.size())
    throw std::invalid_argument(
        "top_face_samples: need CV_8UC3 colour and CV_16UC1 depth of one size");
  std::vector<ColourSamples> out;
  for (const KnownBlock& b : blocks) {
    ColourSamples s;
    s.colour = b.colour;
    const double h = std::max(0.0, b.size / 2 - inset), c = std::cos(b.yaw), sn = std::sin(b.yaw);
    std::vector<cv::Point> square;
    for (const auto& [u, v] : {std::pair{1, 1}, {-1, 1}, {-1, -1}, {1, -1}}) {
      const Eigen::Vector3d w =
          b.top_centre + Eigen::Vector3d(h * (c * u - sn * v), h * (sn * u + c * v), 0);
      if (const auto px = calibration.world_to_pixel(w))
        square.emplace_back(static_cast<int>(std::lround(px->x)),
                            static_cast<int>(std::lround(px->y)));
    }
    if (square.size() != 4) {
      out.push_back(std::move(s));
      continue;
    }
    cv::Mat mask(balanced.size(), CV_8UC1, cv::Scalar(0));
    cv::fillConvexPoly(mask, square, cv::Scalar(255));
    std::vector<cv::Point> inside;
    cv::findNonZero(mask, inside);
    for (const cv::Point& p : inside) {
      const std::uint16_t d = depth_mm.at<std::uint16_t>(p);
      if (d == 0) continue;
      const Eigen::Vector3d w = calibration.pixel_to_world(cv::Point2d(p.x, p.y), d * 1e-3);
      if (std::abs(w.z() - b.top_centre.z()) > 0.003) continue;  // not this top: hidden, covered
      s.bgr.push_back(balanced.at<cv::Vec3b>(p));
    }
    out.push_back(std::move(s));
  }
  return out;
}

ColourRegion parse_colour_region(const std::string& text) {
  const std::size_t colon = text.find(':');
  const std::string what = "region '" + text + "'";
  if (colon == std::string::npos)
    throw Error(what + ": expected COLOUR:x,y,w,h (pixels), e.g. red:600,340,12,12");
  const std::string name = text.substr(0, colon);
  const std::optional<workspace::Colour> c = workspace::colour_from_string(name);
  if (!c) throw Error(what + ": unknown colour '" + name + "'");
  std::array<int, 4> v{};
  std::size_t at = colon + 1;
  for (std::size_t i = 0; i < 4; ++i) {
    const std::size_t end = i < 3 ? text.find(',', at) : text.size();
    const std::string field = end == std::string::npos ? std::string() : text.substr(at, end - at);
    std::size_t used = 0;
    long n = -1;
    try {
      n = std::stol(field, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (field.empty() || used != field.size() || n < 0 || n > 100000)
      throw Error(what + ": '" + field + "' is not a pixel count (x,y,w,h: integers, 0 or more)");
    v[i] = static_cast<int>(n);
    at = end + 1;
  }
  if (v[2] == 0 || v[3] == 0) throw Error(what + ": width and height must be at least 1 px");
  return {*c, cv::Rect(v[0], v[1], v[2], v[3])};
}

std::vector<ColourSamples> region_samples(const cv::Mat& balanced,
                                          const std::vector<ColourRegion>& regions) {
  std::vector<ColourSamples> out;
  const cv::Rect image(0, 0, balanced.cols, balanced.rows);
  for (const ColourRegion& r : regions) {
    if ((r.rect & image) != r.rect)
      throw Error("region " + std::string(workspace::to_string(r.colour)) + ":" +
                  std::to_string(r.rect.x) + "," + std::to_string(r.rect.y) + "," +
                  std::to_string(r.rect.width) + "," + std::to_string(r.rect.height) +
                  " leaves the " + std::to_string(balanced.cols) + "x" +
                  std::to_string(balanced.rows) + " image");
    ColourSamples s;
    s.colour = r.colour;
    for (int y = r.rect.y; y < r.rect.y + r.rect.height; ++y)
      for (int x = r.rect.x; x < r.rect.x + r.rect.width; ++x)
        s.bgr.push_back(balanced.at<cv::Vec3b>(y, x));
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace armlab::host::vision
