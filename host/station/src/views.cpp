// The station's camera views: the frame thread, JPEG encoding per view (colour, depth in
// false colour, the board from above), the detector's overlay and the pixel queries.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "armlab/common/kinematics.hpp"
#include "armlab/common/workspace.hpp"
#include "armlab/host/task/click.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "armlab/host/vision/colour_model.hpp"
#include "armlab/host/vision/detection.hpp"
#include "armlab/host/vision/frame_source.hpp"
#include "controller.pb.h"
#include "core.hpp"

namespace armlab::host::station {

namespace {

// The overlay's detections: once a second (each costs a good part of a core's second on a
// 1280 x 720 frame), and only while someone watches.
constexpr auto kDetectEvery = std::chrono::milliseconds(1000);
constexpr double kBirdseyePxPerMm = 1.0;
constexpr int kJpegQuality = 80;

std::string encode_jpeg(const cv::Mat& image) {
  std::vector<unsigned char> out;
  cv::imencode(".jpg", image, out, {cv::IMWRITE_JPEG_QUALITY, kJpegQuality});
  return {out.begin(), out.end()};
}

// Depth in false colour (turbo, near red, far blue), stretched over the frame's 2nd to 98th
// percentile of valid depths; no data is black.
cv::Mat false_colour(const cv::Mat& depth_mm) {
  std::vector<std::uint16_t> samples;
  samples.reserve(static_cast<std::size_t>(depth_mm.total() / 16 + 1));
  for (int r = 0; r < depth_mm.rows; r += 4)
    for (int c = 0; c < depth_mm.cols; c += 4) {
      const std::uint16_t d = depth_mm.at<std::uint16_t>(r, c);
      if (d != 0) samples.push_back(d);
    }
  cv::Mat grey(depth_mm.size(), CV_8UC1, cv::Scalar(0));
  if (!samples.empty()) {
    std::sort(samples.begin(), samples.end());
    const double lo = samples[samples.size() * 2 / 100];
    const double hi = std::max(lo + 1.0, static_cast<double>(samples[samples.size() * 98 / 100]));
    // near = 255 (red in turbo), far = 0 (blue)
    depth_mm.convertTo(grey, CV_8UC1, -255.0 / (hi - lo), 255.0 * hi / (hi - lo));
  }
  cv::Mat coloured;
  cv::applyColorMap(grey, coloured, cv::COLORMAP_TURBO);
  coloured.setTo(cv::Scalar(0, 0, 0), depth_mm == 0);
  return coloured;
}

json mm(const Eigen::Vector3d& p) {
  return json::array(
      {std::round(p.x() * 1e4) / 10, std::round(p.y() * 1e4) / 10, std::round(p.z() * 1e4) / 10});
}

json px(const cv::Point2d& p) {
  return json::array({std::round(p.x * 10) / 10, std::round(p.y * 10) / 10});
}

}  // namespace

std::optional<View> parse_view(std::string_view name) noexcept {
  if (name == "colour") return View::kColour;
  if (name == "depth") return View::kDepth;
  if (name == "birdseye") return View::kBirdseye;
  return std::nullopt;
}

struct Views::Impl {
  Impl(const StationOptions& o, const Feed& f, EventLog& l, CalibrationStore& c)
      : options(o),
        feed(f),
        log(l),
        calibration(c),
        board(workspace::load_board(o.board)),
        kinematics(o.config),
        detector(vision::detector_options(
            vision::load_colour_model(o.colours.empty() ? vision::default_colour_model_path()
                                                        : o.colours),
            board)) {}

  const StationOptions& options;
  const Feed& feed;  // the arm's angles, for the mask (read without waiting on the host clock)
  EventLog& log;
  CalibrationStore& calibration;
  workspace::Board board;
  kin::ArmKinematics kinematics;
  vision::BlockDetector detector;
  vision::TagDetector tags;
  std::mutex tags_mutex;  // the tag detector is used by one thread at a time

  std::mutex mutex;  // guards below
  std::condition_variable fresh;
  std::shared_ptr<const vision::FrameData> frame;
  std::uint64_t frames = 0;
  std::deque<Clock::time_point> arrivals;  // the last second's frames
  bool connected = false;
  json overlay = json{{"index", 0}, {"blocks", json::array()}, {"tags", json::array()}};
  // The encoded views of the latest frame, by view and width asked for.
  std::map<std::pair<View, int>, Jpeg> encoded;
  // The bird's-eye view of the calibration it was made for.
  std::shared_ptr<const vision::Calibration> birdseye_for;
  std::optional<vision::BirdsEye> birdseye;

  std::atomic<bool> stopping{false};
  std::thread camera_thread, detect_thread;
  // The last request for a frame, an overlay or a pixel: the camera is subscribed to only
  // while someone watches (kWatched), so that an unwatched station costs the twin no renders.
  std::atomic<Clock::rep> watched{0};
  static constexpr auto kWatched = std::chrono::seconds(5);

  void touch() { watched = Clock::now().time_since_epoch().count(); }
  bool is_watched() const {
    return Clock::now() - Clock::time_point(Clock::duration(watched.load())) < kWatched;
  }

  void camera_loop() {
    std::string last_error;
    while (!stopping) {
      if (!is_watched()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        continue;
      }
      try {
        vision::TwinFrameSource source(options.camera, std::chrono::milliseconds(5000));
        {
          const std::lock_guard lock(mutex);
          connected = true;
        }
        if (!last_error.empty()) log.add("camera", "camera " + options.camera + ": connected");
        last_error.clear();
        while (!stopping && is_watched()) {
          std::optional<vision::FrameData> f = source.next();
          if (!f) break;
          auto shared = std::make_shared<const vision::FrameData>(std::move(*f));
          const std::lock_guard lock(mutex);
          frame = std::move(shared);
          ++frames;
          const auto now = Clock::now();
          arrivals.push_back(now);
          while (!arrivals.empty() && now - arrivals.front() > std::chrono::seconds(1))
            arrivals.pop_front();
          encoded.clear();
          fresh.notify_all();
        }
      } catch (const std::exception& e) {
        if (stopping) break;
        if (last_error != e.what()) {
          last_error = e.what();
          log.add("camera", std::string("camera: ") + e.what() + "; trying again");
          spdlog::warn("station: camera: {}", e.what());
        }
      }
      {
        const std::lock_guard lock(mutex);
        connected = false;
      }
      for (int i = 0; i < 10 && !stopping; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }

  std::shared_ptr<const vision::FrameData> latest() {
    const std::lock_guard lock(mutex);
    return frame;
  }

  // The blocks and tags of the latest frame, the arm masked where the controller reads it.
  void detect_loop() {
    std::uint64_t done = 0;
    while (!stopping) {
      std::this_thread::sleep_for(kDetectEvery);
      const auto f = latest();
      const auto cal = calibration.get();
      if (!f || f->index == done || !is_watched()) continue;
      try {
        if (!cal) {
          // Not calibrated yet: only the tags.
          std::vector<vision::TagDetection> found;
          {
            const std::lock_guard t_lock(tags_mutex);
            found = tags.detect(f->colour);
          }
          json t = tags_json(found);
          const std::lock_guard lock(mutex);
          overlay = json{{"index", f->index}, {"blocks", json::array()}, {"tags", std::move(t)}};
          done = f->index;
          continue;
        }
        vision::ArmMask mask;
        mask.kinematics = &kinematics;
        const std::vector<double> p = feed.positions();
        for (std::size_t j = 0; j < mask.q.size() && j < p.size(); ++j) mask.q[j] = p[j];
        const int g = options.config.joint_index(options.config.gripper.joint);
        const double angle =
            g >= 0 && static_cast<std::size_t>(g) < p.size() ? p[static_cast<std::size_t>(g)] : 0.0;
        mask.finger_offset =
            options.config.finger_offset(angle) - options.config.gripper.pad_thickness;
        const auto blocks = detector.detect(*f, *cal, mask);
        std::vector<vision::TagDetection> found;
        {
          const std::lock_guard t_lock(tags_mutex);
          found = vision::detect_expected_tags(tags, f->colour, *cal, board);
        }
        json b = blocks_json(blocks, *cal);
        json t = tags_json(found);
        const std::lock_guard lock(mutex);
        overlay = json{{"index", f->index}, {"blocks", std::move(b)}, {"tags", std::move(t)}};
        done = f->index;
      } catch (const std::exception& e) {
        spdlog::debug("station: detection: {}", e.what());
        done = f->index;
      }
    }
  }

  std::optional<vision::BirdsEye> birdseye_of(const std::shared_ptr<const vision::Calibration>& c) {
    const std::lock_guard lock(mutex);
    if (c != birdseye_for) {
      birdseye_for = c;
      birdseye.reset();
      if (c) birdseye = vision::birdseye(*c, board, kBirdseyePxPerMm);
    }
    return birdseye;
  }

  json blocks_json(const std::vector<vision::DetectedBlock>& blocks,
                   const vision::Calibration& cal) {
    json out = json::parse(vision::to_json(blocks));
    const auto view = birdseye_of(calibration.get());
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      const vision::DetectedBlock& b = blocks[i];
      json& j = out[i];
      j["top_mm"] = mm(b.top_centre);
      if (const auto p = cal.world_to_pixel(b.top_centre)) j["pixel"] = px(*p);
      // The top face's corners, in the camera's pixels and from above.
      const double h = b.edge_mm * 5e-4;
      json corners = json::array(), above = json::array();
      for (int k = 0; k < 4; ++k) {
        const double a = b.yaw + kPi / 4 + k * kPi / 2;
        const Eigen::Vector3d c =
            b.top_centre + Eigen::Vector3d(std::cos(a), std::sin(a), 0) * h * std::sqrt(2.0);
        if (const auto p = cal.world_to_pixel(c)) corners.push_back(px(*p));
        if (view) above.push_back(px(view->to_pixel(c.head<2>())));
      }
      j["corners"] = std::move(corners);
      j["birdseye_corners"] = std::move(above);
      if (view) j["birdseye_pixel"] = px(view->to_pixel(b.top_centre.head<2>()));
    }
    return out;
  }

  json tags_json(const std::vector<vision::TagDetection>& found) {
    json out = json::array();
    for (const vision::TagDetection& t : found) {
      json corners = json::array();
      for (const cv::Point2d& c : t.corners) corners.push_back(px(c));
      out.push_back(json{{"id", t.id}, {"centre", px(t.centre)}, {"corners", std::move(corners)}});
    }
    return out;
  }
};

Views::Views(const StationOptions& options, const Feed& feed, EventLog& log,
             CalibrationStore& calibration)
    : impl_(std::make_unique<Impl>(options, feed, log, calibration)) {
  impl_->camera_thread = std::thread([this] { impl_->camera_loop(); });
  impl_->detect_thread = std::thread([this] { impl_->detect_loop(); });
}

Views::~Views() {
  stop();
}

void Views::stop() {
  if (impl_->stopping.exchange(true)) return;
  impl_->fresh.notify_all();
  if (impl_->camera_thread.joinable()) impl_->camera_thread.join();
  if (impl_->detect_thread.joinable()) impl_->detect_thread.join();
}

void Views::watch() {
  impl_->touch();
}

std::optional<Views::Jpeg> Views::jpeg(View view, std::uint64_t after,
                                       std::chrono::milliseconds wait, int max_width) {
  impl_->touch();
  std::shared_ptr<const vision::FrameData> f;
  {
    std::unique_lock lock(impl_->mutex);
    if (!impl_->fresh.wait_for(lock, wait, [&] {
          return impl_->stopping || (impl_->frame && impl_->frame->index > after);
        }))
      return std::nullopt;
    if (impl_->stopping) return std::nullopt;
    f = impl_->frame;
    const auto it = impl_->encoded.find({view, max_width});
    if (it != impl_->encoded.end() && it->second.index == f->index) return it->second;
  }
  Jpeg out{f->index, f->stamp, 1.0, {}};
  // Shrunk to the width asked for (area averaging; depth by nearest samples, so that no
  // depth is made up between a block and the board).
  const auto shrink = [&](const cv::Mat& full, int interpolation) {
    if (max_width <= 0 || full.cols <= max_width) return full;
    out.scale = static_cast<double>(full.cols) / max_width;
    cv::Mat small;
    cv::resize(
        full, small,
        cv::Size(max_width, std::max(1, static_cast<int>(std::lround(full.rows / out.scale)))), 0,
        0, interpolation);
    out.scale = static_cast<double>(full.cols) / small.cols;
    return small;
  };
  switch (view) {
    case View::kColour:
      out.bytes = encode_jpeg(shrink(f->colour, cv::INTER_AREA));
      break;
    case View::kDepth:
      out.bytes = encode_jpeg(false_colour(shrink(f->depth, cv::INTER_NEAREST)));
      break;
    case View::kBirdseye: {
      const auto b = impl_->birdseye_of(impl_->calibration.get());
      if (!b) return std::nullopt;
      out.bytes = encode_jpeg(shrink(vision::warp_birdseye(f->colour, *b), cv::INTER_AREA));
      break;
    }
  }
  const std::lock_guard lock(impl_->mutex);
  if (impl_->frame && impl_->frame->index == out.index) impl_->encoded[{view, max_width}] = out;
  return out;
}

json Views::pixel(View view, double u, double v) {
  impl_->touch();
  const auto f = impl_->latest();
  if (!f) throw Error("pixel: no camera frame yet (camera " + impl_->options.camera + ")");
  const auto cal = impl_->calibration.get();
  json out{{"view", view == View::kColour  ? "colour"
                    : view == View::kDepth ? "depth"
                                           : "birdseye"},
           {"u", u},
           {"v", v},
           {"index", f->index}};
  if (view == View::kBirdseye) {
    const auto b = impl_->birdseye_of(cal);
    if (!b) throw Error("pixel: the bird's-eye view needs a calibration (press Calibrate)");
    if (u < -0.5 || v < -0.5 || u > b->size.width - 0.5 || v > b->size.height - 0.5)
      throw Error("pixel (" + std::to_string(u) + ", " + std::to_string(v) +
                  ") is outside the bird's-eye image");
    const Eigen::Vector2d w = b->to_world(cv::Point2d(u, v));
    out["world_mm"] = mm(Eigen::Vector3d(w.x(), w.y(), 0));
    out["depth_mm"] = nullptr;
    return out;
  }
  if (u < -0.5 || v < -0.5 || u > f->colour.cols - 0.5 || v > f->colour.rows - 0.5)
    throw Error("pixel (" + std::to_string(u) + ", " + std::to_string(v) + ") is outside the " +
                std::to_string(f->colour.cols) + " x " + std::to_string(f->colour.rows) + " image");
  const auto d = vision::sample_depth(f->depth, cv::Point2d(u, v), 2);
  out["depth_mm"] = d ? json(std::round(*d * 1e4) / 10) : json(nullptr);
  if (!cal) {
    out["world_mm"] = nullptr;
    return out;
  }
  out["world_mm"] = mm(task::click_to_world(*f, *cal, cv::Point2d(u, v)));
  return out;
}

json Views::overlay() {
  impl_->touch();
  const std::lock_guard lock(impl_->mutex);
  return impl_->overlay;
}

json Views::summary() {
  const auto cal = impl_->calibration.get();
  const std::lock_guard lock(impl_->mutex);
  json out{{"frames", impl_->frames},
           {"fps", static_cast<double>(impl_->arrivals.size())},
           {"connected", impl_->connected},
           {"calibrated", cal != nullptr}};
  if (cal)
    out["calibration"] = {{"reprojection_rms_px", cal->reprojection_rms},
                          {"tags_used", cal->tags_used}};
  if (impl_->frame) {
    out["width"] = impl_->frame->colour.cols;
    out["height"] = impl_->frame->colour.rows;
  }
  if (impl_->birdseye) {
    out["birdseye"] = {{"width", impl_->birdseye->size.width},
                       {"height", impl_->birdseye->size.height}};
  }
  return out;
}

void Views::load_calibration(const std::filesystem::path& path) {
  impl_->calibration.set(
      std::make_shared<const vision::Calibration>(vision::load_calibration(path)));
}

std::optional<std::string> Views::calibrate_from_latest() {
  impl_->touch();
  const auto f = impl_->latest();
  if (!f) return "no camera frame yet";
  try {
    const std::lock_guard t_lock(impl_->tags_mutex);
    auto c = std::make_shared<vision::Calibration>(
        vision::calibrate_extrinsics(impl_->tags, f->colour, impl_->board, f->intrinsics));
    impl_->calibration.set(std::move(c));
    return std::nullopt;
  } catch (const std::exception& e) {
    return std::string(e.what());
  }
}

}  // namespace armlab::host::station
