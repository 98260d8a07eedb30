#include "armlab/host/vision/intrinsics.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cfloat>
#include <cmath>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "armlab/common/camera_model.hpp"
#include "armlab/common/error.hpp"
#include "armlab/common/text.hpp"
#include "armlab/common/yaml_reader.hpp"
#include "intrinsics_yaml.hpp"

namespace armlab::host::vision {

namespace {

constexpr int kMaxPatternSide = 64;

void check_pattern(PatternSize p) {
  if (p.cols < 2 || p.cols > kMaxPatternSide || p.rows < 2 || p.rows > kMaxPatternSide) {
    throw ConfigError("checkerboard pattern " + std::to_string(p.cols) + "x" +
                      std::to_string(p.rows) +
                      ": inner corners per row and per column must be 2.." +
                      std::to_string(kMaxPatternSide) + " each");
  }
}

std::string pattern_text(PatternSize p) {
  return std::to_string(p.cols) + "x" + std::to_string(p.rows);
}

std::string size_text(const cv::Mat& m) {
  return std::to_string(m.cols) + "x" + std::to_string(m.rows);
}

std::string name_list(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// 8-bit grey of a BGR, BGRA or grey image; `what` names it in errors.
cv::Mat to_grey(const cv::Mat& image, const std::string& what) {
  if (image.empty()) throw Error(what + " is empty");
  cv::Mat grey;
  switch (image.type()) {
    case CV_8UC3:
      cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
      break;
    case CV_8UC4:
      cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
      break;
    case CV_8UC1:
      grey = image;
      break;
    default:
      throw Error(what + ": OpenCV type " + std::to_string(image.type()) +
                  " is not 8-bit BGR, BGRA or grey");
  }
  return grey;
}

std::vector<cv::Point3f> object_points(PatternSize p, double square) {
  std::vector<cv::Point3f> out;
  out.reserve(static_cast<std::size_t>(p.cols * p.rows));
  for (int j = 0; j < p.rows; ++j) {
    for (int i = 0; i < p.cols; ++i)
      out.emplace_back(static_cast<float>(i * square), static_cast<float>(j * square), 0.0F);
  }
  return out;
}

std::optional<std::vector<cv::Point2f>> find_in_grey(const cv::Mat& grey, PatternSize pattern) {
  std::vector<cv::Point2f> corners;
  const cv::Size size(pattern.cols, pattern.rows);
  // A global threshold of the equalised image first: quick whether the board is there or not.
  constexpr int kQuick = cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK;
  bool found = cv::findChessboardCorners(grey, size, corners, kQuick);
  if (!found) {
    // Then adaptive thresholds, which cope with uneven light but take seconds to give up on
    // a large image full of square shapes (the twin's board grid, a tiled floor): on a
    // half-resolution copy of a large image. Its corners, scaled back (the centre of half
    // pixel i is full pixel 2 i + 0.5), seed cornerSubPix at full resolution below.
    const bool large = std::max(grey.cols, grey.rows) > 800;
    cv::Mat search = grey;
    if (large) cv::resize(grey, search, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
    found = cv::findChessboardCorners(search, size, corners, kQuick | cv::CALIB_CB_ADAPTIVE_THRESH);
    if (found && large) {
      for (cv::Point2f& c : corners) c = c * 2.0F + cv::Point2f(0.5F, 0.5F);
    }
  }
  if (!found) return std::nullopt;
  // The window's half width from the nearest neighbouring corners along rows and columns.
  const auto at = [&](int i, int j) {
    return corners[static_cast<std::size_t>(j * pattern.cols + i)];
  };
  double spacing = 1e9;  // [px]
  for (int j = 0; j < pattern.rows; ++j) {
    for (int i = 0; i < pattern.cols; ++i) {
      if (i + 1 < pattern.cols) spacing = std::min(spacing, cv::norm(at(i + 1, j) - at(i, j)));
      if (j + 1 < pattern.rows) spacing = std::min(spacing, cv::norm(at(i, j + 1) - at(i, j)));
    }
  }
  const int half = std::clamp(static_cast<int>(0.45 * spacing), 3, 11);
  cv::cornerSubPix(grey, corners, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 50, 1e-3));
  return corners;
}

}  // namespace

// ---- the intrinsics map (intrinsics_yaml.hpp) -----------------------------------------------

namespace detail {

void emit_intrinsics(YAML::Emitter& e, const Intrinsics& k) {
  e << YAML::BeginMap;
  e << YAML::Key << "width" << YAML::Value << k.width;
  e << YAML::Key << "height" << YAML::Value << k.height;
  e << YAML::Key << "fx" << YAML::Value << k.fx;
  e << YAML::Key << "fy" << YAML::Value << k.fy;
  e << YAML::Key << "cx" << YAML::Value << k.cx;
  e << YAML::Key << "cy" << YAML::Value << k.cy;
  e << YAML::Key << "distortion" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (const double d : k.distortion) e << d;
  e << YAML::EndSeq << YAML::EndMap;
}

Intrinsics parse_intrinsics(const YAML::Node& node, const std::string& where) {
  if (!node || !node.IsMap()) throw ConfigError(where + ": missing");
  std::string field;
  try {
    const auto number = [&](const std::string& name) {
      field = name;
      const YAML::Node n = node[name];
      if (!n) throw ConfigError(where + "." + name + ": missing");
      return n.as<double>();
    };
    // An image side: a whole number of pixels, 1..camera::kMaxImageSide (checked before the
    // cast: a double beyond int's range does not convert).
    constexpr int kMaxSide = armlab::camera::kMaxImageSide;
    const auto side = [&](const std::string& name) {
      const double v = number(name);
      if (!(v >= 1 && v <= kMaxSide) || v != std::floor(v)) {
        std::ostringstream m;
        m << where << "." << name << ": " << v << " is not a whole number of pixels in 1.."
          << kMaxSide;
        throw ConfigError(m.str());
      }
      return static_cast<int>(v);
    };
    Intrinsics out;
    out.width = side("width");
    out.height = side("height");
    out.fx = number("fx");
    out.fy = number("fy");
    out.cx = number("cx");
    out.cy = number("cy");
    field = "distortion";
    const YAML::Node d = node["distortion"];
    if (d) {
      if (!d.IsSequence() || d.size() != 5)
        throw ConfigError(where + ".distortion: expected 5 numbers (k1 k2 p1 p2 k3)");
      for (std::size_t i = 0; i < 5; ++i) {
        field = "distortion[" + std::to_string(i) + "]";
        out.distortion[i] = d[i].as<double>();
      }
    }
    // The rules every camera model meets (focal lengths > 0, a principal point inside the
    // image, finite distortion), as a streamed or recorded frame's intrinsics do.
    armlab::camera::validate(out, where);
    return out;
  } catch (const YAML::Exception& e) {
    throw ConfigError(where + "." + field + ": " + valid_utf8(e.what()));
  }
}

}  // namespace detail

// ---- images and corners -------------------------------------------------------------------

PatternSize parse_pattern(const std::string& text) {
  const auto fail = [&]() -> PatternSize {
    throw ConfigError("checkerboard pattern '" + text +
                      "': expected COLSxROWS, inner corners per row and per column (e.g. 9x6)");
  };
  const std::size_t x = lower(text).find('x');
  if (x == std::string::npos || x == 0 || x + 1 >= text.size()) return fail();
  const std::string a = text.substr(0, x), b = text.substr(x + 1);
  const auto digits = [](const std::string& s) {
    return s.size() <= 4 &&
           std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  if (!digits(a) || !digits(b)) return fail();
  const PatternSize p{std::stoi(a), std::stoi(b)};
  check_pattern(p);
  return p;
}

std::vector<CalibrationImage> load_calibration_images(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw ConfigError("calibration images: " + dir.string() + " is not a folder");
  std::vector<std::filesystem::path> colour, any;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    const std::string name = lower(entry.path().filename().string());
    // A recorded folder also holds 16-bit depth PNGs: take its colour frames only.
    if (ends_with(name, "_colour.png")) colour.push_back(entry.path());
    if (ends_with(name, ".png") || ends_with(name, ".jpg") || ends_with(name, ".jpeg"))
      any.push_back(entry.path());
  }
  if (ec) throw IoError("calibration images: cannot list " + dir.string() + ": " + ec.message());
  std::vector<std::filesystem::path>& files = colour.empty() ? any : colour;
  if (files.empty())
    throw ConfigError("calibration images: " + dir.string() +
                      " holds no *_colour.png, .png, .jpg or .jpeg file");
  std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) {
    return a.filename().string() < b.filename().string();
  });
  std::vector<CalibrationImage> out;
  out.reserve(files.size());
  for (const auto& f : files) {
    cv::Mat image = cv::imread(f.string(), cv::IMREAD_COLOR);
    if (image.empty()) throw IoError("calibration images: cannot decode " + f.string());
    out.push_back({f.filename().string(), std::move(image)});
  }
  return out;
}

std::optional<std::vector<cv::Point2f>> find_checkerboard(const cv::Mat& image,
                                                          PatternSize pattern) {
  check_pattern(pattern);
  return find_in_grey(to_grey(image, "checkerboard image"), pattern);
}

// ---- calibration --------------------------------------------------------------------------

namespace {

// The inputs calibrate_intrinsics refuses before it looks for the pattern.
void check_calibration_inputs(const std::vector<CalibrationImage>& images, PatternSize pattern,
                              double square, const IntrinsicsOptions& options) {
  check_pattern(pattern);
  if (!(square > 0 && square <= 1)) {
    std::ostringstream m;
    m << "intrinsic calibration: square " << square << " m must be in (0, 1] m";
    throw ConfigError(m.str());
  }
  if (options.min_images < 3)
    throw ConfigError("intrinsic calibration: min_images " + std::to_string(options.min_images) +
                      " must be >= 3 (the method needs three views of a plane)");
  if (images.empty()) throw Error("intrinsic calibration: no images");
  for (const CalibrationImage& im : images) {
    if (im.image.empty()) throw Error("intrinsic calibration: image " + im.name + " is empty");
    if (im.image.size() != images.front().image.size())
      throw Error("intrinsic calibration: image " + im.name + " is " + size_text(im.image) + ", " +
                  images.front().name + " is " + size_text(images.front().image) +
                  ": all images must have one size");
  }
}

// The pattern's corners in each image: a view where found, else the image's name in
// out.not_found. Refuses fewer than options.min_images views.
std::vector<std::vector<cv::Point2f>> find_views(const std::vector<CalibrationImage>& images,
                                                 PatternSize pattern,
                                                 const IntrinsicsOptions& options,
                                                 IntrinsicsCalibration& out) {
  std::vector<std::vector<cv::Point2f>> image_points;
  for (const CalibrationImage& im : images) {
    auto corners =
        find_in_grey(to_grey(im.image, "intrinsic calibration: image " + im.name), pattern);
    if (!corners) {
      out.not_found.push_back(im.name);
      continue;
    }
    CalibrationView v;
    v.name = im.name;
    v.corners = *corners;
    out.views.push_back(std::move(v));
    image_points.push_back(std::move(*corners));
  }
  if (out.views.size() < options.min_images) {
    throw Error(
        "intrinsic calibration: the " + pattern_text(pattern) + " pattern was found in " +
        std::to_string(out.views.size()) + " of " + std::to_string(images.size()) +
        " images, need at least " + std::to_string(options.min_images) +
        (out.not_found.empty() ? std::string() : "; not found in: " + name_list(out.not_found)) +
        (out.views.empty() ? std::string(" (the pattern counts inner corners, where four squares "
                                         "meet: a board of 10 x 7 squares is 9x6)")
                           : std::string()));
  }
  return image_points;
}

// cv::calibrateCamera's results into out: the intrinsics, their standard deviations, and
// each view's error and board pose.
void take_results(const cv::Size& size, const cv::Mat& k, const cv::Mat& dist,
                  const cv::Mat& std_intrinsic, const cv::Mat& per_view,
                  const std::vector<cv::Mat>& rvecs, const std::vector<cv::Mat>& tvecs,
                  IntrinsicsCalibration& out) {
  Intrinsics& in = out.intrinsics;
  in.width = size.width;
  in.height = size.height;
  in.fx = k.at<double>(0, 0);
  in.fy = k.at<double>(1, 1);
  in.cx = k.at<double>(0, 2);
  in.cy = k.at<double>(1, 2);
  for (int i = 0; i < 5 && i < static_cast<int>(dist.total()); ++i)
    in.distortion[static_cast<std::size_t>(i)] = dist.at<double>(i);
  // stdDeviationsIntrinsics: fx, fy, cx, cy, k1, k2, p1, p2, k3, then the rational and
  // prism terms this model does not use.
  const auto sd = [&](int i) {
    return i < static_cast<int>(std_intrinsic.total()) ? std_intrinsic.at<double>(i) : 0.0;
  };
  out.sigma.fx = sd(0), out.sigma.fy = sd(1), out.sigma.cx = sd(2), out.sigma.cy = sd(3);
  for (int i = 0; i < 5; ++i) out.sigma.distortion[static_cast<std::size_t>(i)] = sd(4 + i);
  for (std::size_t v = 0; v < out.views.size(); ++v) {
    out.views[v].rms = per_view.at<double>(static_cast<int>(v));
    cv::Matx33d r;
    cv::Rodrigues(rvecs[v], r);
    Eigen::Isometry3d& t = out.views[v].camera_from_board;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) t.linear()(i, j) = r(i, j);
      t.translation()(i) = tvecs[v].at<double>(i);
    }
  }
}

}  // namespace

IntrinsicsCalibration calibrate_intrinsics(const std::vector<CalibrationImage>& images,
                                           PatternSize pattern, double square,
                                           const IntrinsicsOptions& options) {
  check_calibration_inputs(images, pattern, square, options);
  IntrinsicsCalibration out;
  out.pattern = pattern;
  out.square = square;
  const std::vector<std::vector<cv::Point2f>> image_points =
      find_views(images, pattern, options, out);

  const std::vector<std::vector<cv::Point3f>> object(image_points.size(),
                                                     object_points(pattern, square));
  const cv::Size size = images.front().image.size();
  int flags = 0;
  if (options.fix_k3) flags |= cv::CALIB_FIX_K3;
  if (options.zero_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  cv::Mat k, dist, std_intrinsic, std_extrinsic, per_view;
  std::vector<cv::Mat> rvecs, tvecs;
  try {
    out.rms = cv::calibrateCamera(
        object, image_points, size, k, dist, rvecs, tvecs, std_intrinsic, std_extrinsic, per_view,
        flags, cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, DBL_EPSILON));
  } catch (const cv::Exception& e) {
    throw Error("intrinsic calibration: cv::calibrateCamera failed on " +
                std::to_string(image_points.size()) + " views: " + e.what());
  }
  take_results(size, k, dist, std_intrinsic, per_view, rvecs, tvecs, out);
  return out;
}

// ---- YAML -----------------------------------------------------------------------------------

void save_intrinsics(const std::filesystem::path& path, const IntrinsicsCalibration& c) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::Comment(
      "armlab camera intrinsics from a checkerboard (armlab-host calibrate-intrinsics). Pixel "
      "centres at integers; distortion Brown-Conrady in OpenCV's order [k1, k2, p1, p2, k3].");
  e << YAML::BeginMap << YAML::Key << "intrinsics" << YAML::Value;
  detail::emit_intrinsics(e, c.intrinsics);
  e << YAML::Key << "intrinsic_calibration" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "reprojection_rms_px" << YAML::Value << c.rms;
  e << YAML::Key << "pattern" << YAML::Value << YAML::Flow << YAML::BeginSeq << c.pattern.cols
    << c.pattern.rows << YAML::EndSeq;
  e << YAML::Key << "square_m" << YAML::Value << c.square;
  e << YAML::Key << "sigma" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "fx" << YAML::Value << c.sigma.fx;
  e << YAML::Key << "fy" << YAML::Value << c.sigma.fy;
  e << YAML::Key << "cx" << YAML::Value << c.sigma.cx;
  e << YAML::Key << "cy" << YAML::Value << c.sigma.cy;
  e << YAML::Key << "distortion" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (const double d : c.sigma.distortion) e << d;
  e << YAML::EndSeq << YAML::EndMap;
  e << YAML::Key << "views" << YAML::Value << YAML::BeginSeq;
  for (const CalibrationView& v : c.views) {
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "image" << YAML::Value << v.name << YAML::Key
      << "rms_px" << YAML::Value << v.rms << YAML::EndMap;
  }
  e << YAML::EndSeq;
  e << YAML::Key << "not_found" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (const std::string& n : c.not_found) e << n;
  e << YAML::EndSeq << YAML::EndMap << YAML::EndMap;
  std::ofstream out(path);
  out << e.c_str() << "\n";
  if (!out) throw IoError("intrinsics: cannot write " + path.string());
}

Intrinsics load_intrinsics(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError("intrinsics: cannot read " + path.string());
  std::stringstream text;
  text << in.rdbuf();
  return parse_intrinsics_file(text.str(), path.string());
}

Intrinsics parse_intrinsics_file(const std::string& yaml_text, const std::string& source_name) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source_name + ": " + valid_utf8(e.what()));
  }
  refuse_repeated_keys(root, source_name);
  if (root.IsMap() && root["intrinsics"])
    return detail::parse_intrinsics(root["intrinsics"], source_name + ": intrinsics");
  if (root.IsMap() && root["calibration"] && root["calibration"].IsMap())
    return detail::parse_intrinsics(root["calibration"]["intrinsics"],
                                    source_name + ": calibration.intrinsics");
  throw ConfigError(source_name + ": no 'intrinsics' map (nor calibration.intrinsics)");
}

}  // namespace armlab::host::vision
