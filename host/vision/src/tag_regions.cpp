// Where the calibrated board tags are expected in the image, and their detection there only.
#include <algorithm>
#include <cmath>
#include <string>

#include "armlab/common/error.hpp"
#include "armlab/host/vision/calibration.hpp"

namespace armlab::host::vision {

std::vector<cv::Rect> expected_tag_regions(const Calibration& calibration,
                                           const workspace::Board& board, cv::Size image,
                                           const TagSearch& search) {
  if (!(search.scale >= 1.0))
    throw Error("tag search: scale " + std::to_string(search.scale) + " is below 1");
  if (search.margin_px < 0)
    throw Error("tag search: margin " + std::to_string(search.margin_px) + " px is negative");
  const cv::Rect frame(0, 0, image.width, image.height);
  std::vector<cv::Rect> out;
  for (const workspace::BoardTag& tag : board.tags) {
    double u0 = 1e18, v0 = 1e18, u1 = -1e18, v1 = -1e18;
    bool visible = true;
    for (const Eigen::Vector3d& corner : workspace::tag_corners(board, tag)) {
      const std::optional<cv::Point2d> px = calibration.world_to_pixel(corner);
      if (!px) {
        visible = false;
        break;
      }
      u0 = std::min(u0, px->x);
      v0 = std::min(v0, px->y);
      u1 = std::max(u1, px->x);
      v1 = std::max(v1, px->y);
    }
    if (!visible) continue;
    const double half = search.scale * std::max(u1 - u0, v1 - v0) / 2 + search.margin_px;
    const double cu = (u0 + u1) / 2, cv_ = (v0 + v1) / 2;
    if (!(std::abs(cu) < 1e6 && std::abs(cv_) < 1e6 && half < 1e6)) continue;
    const cv::Rect window(cv::Point(static_cast<int>(std::floor(cu - half)),
                                    static_cast<int>(std::floor(cv_ - half))),
                          cv::Point(static_cast<int>(std::ceil(cu + half)) + 1,
                                    static_cast<int>(std::ceil(cv_ + half)) + 1));
    const cv::Rect clipped = window & frame;
    if (clipped.area() > 0) out.push_back(clipped);
  }
  return out;
}

std::vector<TagDetection> detect_expected_tags(const TagDetector& detector, const cv::Mat& image,
                                               const Calibration& calibration,
                                               const workspace::Board& board,
                                               const TagSearch& search, int max_hamming) {
  return detector.detect_in(image, expected_tag_regions(calibration, board, image.size(), search),
                            max_hamming);
}

}  // namespace armlab::host::vision
