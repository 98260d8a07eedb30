// The block detector's output: JSON and the annotated frame (see detection.hpp).
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <utility>

#include "armlab/host/vision/detection.hpp"

namespace armlab::host::vision {

std::string to_json(const std::vector<DetectedBlock>& blocks) {
  nlohmann::json arr = nlohmann::json::array();
  for (const DetectedBlock& b : blocks) {
    arr.push_back({{"x", b.top_centre.x()},
                   {"y", b.top_centre.y()},
                   {"z", b.top_centre.z()},
                   {"yaw", b.yaw},
                   {"size", std::string(workspace::to_string(b.size))},
                   {"edge_mm", b.edge_mm},
                   {"colour", std::string(workspace::to_string(b.colour))},
                   {"level", b.level},
                   {"confidence", b.confidence},
                   {"distractor", b.distractor},
                   {"shape", std::string(workspace::to_string(b.shape))}});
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
    const bool oblong =
        b.shape == workspace::Shape::kSemicircle || b.shape == workspace::Shape::kArch;
    const double hv = oblong ? h / 2 : h;  // an oblong top's outline: its rectangle
    std::vector<cv::Point> square;
    for (const auto& [u, v] : {std::pair{1, 1}, {-1, 1}, {-1, -1}, {1, -1}}) {
      const Eigen::Vector3d w =
          b.top_centre + Eigen::Vector3d(h * c * u - hv * s * v, h * s * u + hv * c * v, 0);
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
    const std::string label =
        std::to_string(n) + " " + std::string(workspace::to_string(b.colour)) + " " +
        std::string(b.distractor ? workspace::to_string(b.shape) : workspace::to_string(b.size)) +
        " L" + std::to_string(b.level) + " " + conf;
    const cv::Point at = cp + cv::Point(18, -18);
    cv::putText(out, label, at, cv::FONT_HERSHEY_SIMPLEX, 0.45, shadow, 3, cv::LINE_AA);
    cv::putText(out, label, at, cv::FONT_HERSHEY_SIMPLEX, 0.45, ink, 1, cv::LINE_AA);
  }
  return out;
}

}  // namespace armlab::host::vision
