// libapriltag's tagStandard41h12 detector over OpenCV images: the whole frame, or only
// regions of it (the drift check looks where the calibration expects the tags).
#include <apriltag/apriltag.h>
#include <apriltag/tagStandard41h12.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

#include "armlab/common/error.hpp"
#include "armlab/host/vision/calibration.hpp"

namespace armlab::host::vision {

namespace {

void check_type(const cv::Mat& image) {
  if (image.type() != CV_8UC3 && image.type() != CV_8UC1)
    throw Error("tag detection: image type " + std::to_string(image.type()) +
                " is neither CV_8UC3 (BGR) nor CV_8UC1");
}

// A continuous CV_8UC1 copy (or view) of a BGR or grey image.
cv::Mat grey_of(const cv::Mat& image) {
  check_type(image);
  cv::Mat grey;
  if (image.type() == CV_8UC3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else
    grey = image;
  return grey.isContinuous() ? grey : grey.clone();
}

// libapriltag's detections in `grey` as TagDetections shifted by `offset` [px] (the region's
// origin), appended to `out`.
void detect_into(apriltag_detector_t* detector, const cv::Mat& grey, cv::Point offset,
                 int max_hamming, std::vector<TagDetection>& out) {
  image_u8_t im{grey.cols, grey.rows, static_cast<int>(grey.step[0]), grey.data};
  zarray_t* found = apriltag_detector_detect(detector, &im);
  for (int i = 0; i < zarray_size(found); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(found, i, &d);
    if (d->hamming > max_hamming) continue;
    TagDetection t;
    t.id = d->id;
    t.hamming = d->hamming;
    t.decision_margin = static_cast<double>(d->decision_margin);
    // libapriltag puts pixel centres at +0.5.
    const double ox = offset.x - 0.5, oy = offset.y - 0.5;
    for (std::size_t k = 0; k < 4; ++k) t.corners[k] = {d->p[k][0] + ox, d->p[k][1] + oy};
    t.centre = {d->c[0] + ox, d->c[1] + oy};
    out.push_back(t);
  }
  apriltag_detections_destroy(found);
}

void sort_by_id(std::vector<TagDetection>& tags) {
  std::sort(tags.begin(), tags.end(),
            [](const TagDetection& a, const TagDetection& b) { return a.id < b.id; });
}

// `regions` clipped to `frame`, each origin moved down to a multiple of `align` [px], and
// overlapping ones merged until none overlap.
std::vector<cv::Rect> tiled_regions(const std::vector<cv::Rect>& regions, const cv::Rect& frame,
                                    int align) {
  std::vector<cv::Rect> out;
  for (const cv::Rect& r : regions) {
    const int x0 = std::max(0, r.x) / align * align, y0 = std::max(0, r.y) / align * align;
    const cv::Rect snapped =
        cv::Rect(cv::Point(x0, y0), cv::Point(r.x + r.width, r.y + r.height)) & frame;
    if (snapped.area() > 0) out.push_back(snapped);
  }
  for (bool merged = true; merged;) {
    merged = false;
    for (std::size_t i = 0; i < out.size() && !merged; ++i)
      for (std::size_t k = i + 1; k < out.size() && !merged; ++k)
        if ((out[i] & out[k]).area() > 0) {
          out[i] |= out[k];
          out.erase(out.begin() + static_cast<std::ptrdiff_t>(k));
          merged = true;
        }
  }
  return out;
}

}  // namespace

struct TagDetector::Impl {
  apriltag_family_t* family = nullptr;
  apriltag_detector_t* detector = nullptr;
};

TagDetector::TagDetector(int threads) : TagDetector(TagDetectorOptions{threads, 1.0F}) {}

TagDetector::TagDetector(const TagDetectorOptions& options)
    : options_(options), impl_(std::make_unique<Impl>()) {
  if (!(options.quad_decimate >= 1.0F && options.quad_decimate <= 8.0F))
    throw Error("tag detection: quad_decimate " + std::to_string(options.quad_decimate) +
                " is outside [1, 8]");
  impl_->family = tagStandard41h12_create();
  impl_->detector = apriltag_detector_create();
  if (impl_->family == nullptr || impl_->detector == nullptr)
    throw Error("apriltag: cannot create the tagStandard41h12 detector");
  apriltag_detector_add_family_bits(impl_->detector, impl_->family, 1);
  impl_->detector->quad_decimate = options.quad_decimate;
  impl_->detector->quad_sigma = 0.0F;
  impl_->detector->refine_edges = true;
  impl_->detector->nthreads = std::max(1, options.threads);
}

TagDetector::~TagDetector() {
  if (impl_->detector != nullptr) apriltag_detector_destroy(impl_->detector);
  if (impl_->family != nullptr) tagStandard41h12_destroy(impl_->family);
}

std::vector<TagDetection> TagDetector::detect(const cv::Mat& image, int max_hamming) const {
  std::vector<TagDetection> out;
  detect_into(impl_->detector, grey_of(image), {0, 0}, max_hamming, out);
  sort_by_id(out);
  return out;
}

std::vector<TagDetection> TagDetector::detect_in(const cv::Mat& image,
                                                 const std::vector<cv::Rect>& regions,
                                                 int max_hamming) const {
  check_type(image);
  // libapriltag thresholds on 4 x 4 tiles of the (decimated) image, counted from its origin.
  const int align = 4 * std::max(1, static_cast<int>(std::lround(options_.quad_decimate)));
  std::vector<TagDetection> out;
  for (const cv::Rect& r : tiled_regions(regions, {0, 0, image.cols, image.rows}, align))
    detect_into(impl_->detector, grey_of(image(r)), r.tl(), max_hamming, out);
  sort_by_id(out);
  return out;
}

}  // namespace armlab::host::vision
