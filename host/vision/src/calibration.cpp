#include "armlab/host/vision/calibration.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "armlab/common/error.hpp"
#include "armlab/common/text.hpp"
#include "armlab/common/yaml_reader.hpp"
#include "intrinsics_yaml.hpp"

namespace armlab::host::vision {

// ---- conversions ----------------------------------------------------------------------------

namespace {

cv::Matx33d to_cv(const Eigen::Matrix3d& m) {
  cv::Matx33d out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = m(r, c);
  return out;
}

std::string id_list(const std::vector<int>& ids) {
  std::string s;
  for (const int id : ids) s += (s.empty() ? "" : ", ") + std::to_string(id);
  return s;
}

}  // namespace

std::optional<cv::Point2d> Calibration::world_to_pixel(const Eigen::Vector3d& world) const {
  const Eigen::Vector3d pc = world_from_camera.inverse() * world;
  if (pc.z() <= 1e-9) return std::nullopt;
  const double x = pc.x() / pc.z(), y = pc.y() / pc.z();
  const auto& d = intrinsics.distortion;
  const double r2 = x * x + y * y;
  const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
  const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
  const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
  return cv::Point2d(intrinsics.fx * xd + intrinsics.cx, intrinsics.fy * yd + intrinsics.cy);
}

Eigen::Vector3d Calibration::pixel_ray(const cv::Point2d& pixel) const {
  double x = (pixel.x - intrinsics.cx) / intrinsics.fx;
  double y = (pixel.y - intrinsics.cy) / intrinsics.fy;
  bool distorted = false;
  for (const double d : intrinsics.distortion) distorted = distorted || d != 0.0;
  if (distorted) {
    const std::vector<cv::Point2d> in{pixel};
    std::vector<cv::Point2d> out;
    cv::undistortPoints(
        in, out, cv::Mat(camera_matrix(intrinsics)), distortion_mat(intrinsics), cv::noArray(),
        cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-12));
    x = out[0].x;
    y = out[0].y;
  }
  return {x, y, 1.0};
}

Eigen::Vector3d Calibration::pixel_to_world(const cv::Point2d& pixel, double depth) const {
  return world_from_camera * (pixel_ray(pixel) * depth);
}

std::optional<Eigen::Vector3d> Calibration::pixel_to_plane(const cv::Point2d& pixel,
                                                           double plane_z) const {
  const Eigen::Vector3d dir = world_from_camera.linear() * pixel_ray(pixel);
  const Eigen::Vector3d origin = world_from_camera.translation();
  if (std::abs(dir.z()) < 1e-12) return std::nullopt;
  const double t = (plane_z - origin.z()) / dir.z();
  if (t <= 0) return std::nullopt;
  return origin + t * dir;
}

std::optional<double> sample_depth(const cv::Mat& depth_mm, const cv::Point2d& pixel, int radius) {
  if (depth_mm.type() != CV_16UC1)
    throw Error("sample_depth: depth image type " + std::to_string(depth_mm.type()) +
                " is not CV_16UC1");
  const int u = static_cast<int>(std::lround(pixel.x)), v = static_cast<int>(std::lround(pixel.y));
  std::vector<std::uint16_t> values;
  for (int r = std::max(0, v - radius); r <= std::min(depth_mm.rows - 1, v + radius); ++r) {
    for (int c = std::max(0, u - radius); c <= std::min(depth_mm.cols - 1, u + radius); ++c) {
      const std::uint16_t d = depth_mm.at<std::uint16_t>(r, c);
      if (d != 0) values.push_back(d);
    }
  }
  if (values.empty()) return std::nullopt;
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  double m = *mid;
  if (values.size() % 2 == 0) {
    const auto below = std::max_element(values.begin(), mid);
    m = (m + *below) / 2;
  }
  return m * 1e-3;
}

// ---- calibration ----------------------------------------------------------------------------

namespace {

// The best detection (largest decision margin) of each board tag.
std::map<int, const TagDetection*> best_board_detections(
    const std::vector<TagDetection>& detections, const workspace::Board& board) {
  std::map<int, const TagDetection*> seen;
  for (const TagDetection& d : detections) {
    const bool on_board = std::any_of(board.tags.begin(), board.tags.end(),
                                      [&](const workspace::BoardTag& t) { return t.id == d.id; });
    if (!on_board) continue;
    auto [it, inserted] = seen.emplace(d.id, &d);
    if (!inserted && d.decision_margin > it->second->decision_margin) it->second = &d;
  }
  return seen;
}

// Throws unless the required tags (all of the board's when none are named) and at least
// min_tags were seen, naming the tags missing.
void require_tags(const std::map<int, const TagDetection*>& seen, const workspace::Board& board,
                  const CalibrationOptions& options) {
  std::vector<int> missing, required;
  if (options.required_tags.empty()) {
    for (const workspace::BoardTag& t : board.tags) required.push_back(t.id);
  } else {
    required = options.required_tags;
  }
  for (const int id : required)
    if (seen.count(id) == 0) missing.push_back(id);
  std::vector<int> all_missing;
  for (const workspace::BoardTag& t : board.tags)
    if (seen.count(t.id) == 0) all_missing.push_back(t.id);
  const std::size_t need = std::max<std::size_t>(options.min_tags, 1);
  if (!missing.empty() || seen.size() < need) {
    std::sort(all_missing.begin(), all_missing.end());
    throw Error("calibration: " + std::to_string(seen.size()) + " of " +
                std::to_string(board.tags.size()) + " board tags visible, need " +
                (options.required_tags.empty() ? std::string("all ") + std::to_string(need)
                                               : std::string("tags ") + id_list(required)) +
                "; missing tag ids: " + id_list(all_missing));
  }
}

// The camera's pose from the corners' world points and pixels (IPPE, refined by
// Levenberg-Marquardt) into out.world_from_camera, and the corners' reprojection RMS.
void solve_pose(const std::vector<cv::Point3d>& object, const std::vector<cv::Point2d>& image,
                Calibration& out) {
  const cv::Mat k(camera_matrix(out.intrinsics));
  const cv::Mat dist = distortion_mat(out.intrinsics);
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(object, image, k, dist, rvec, tvec, false, cv::SOLVEPNP_IPPE))
    throw Error("calibration: solvePnP (IPPE) found no pose from " + std::to_string(object.size()) +
                " corners");
  cv::solvePnPRefineLM(
      object, image, k, dist, rvec, tvec,
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  std::vector<cv::Point2d> reprojected;
  cv::projectPoints(object, rvec, tvec, k, dist, reprojected);
  double sum = 0;
  for (std::size_t i = 0; i < image.size(); ++i) {
    const cv::Point2d e = reprojected[i] - image[i];
    sum += e.dot(e);
  }
  out.reprojection_rms = std::sqrt(sum / static_cast<double>(image.size()));
  cv::Matx33d r;
  cv::Rodrigues(rvec, r);
  Eigen::Isometry3d camera_from_world = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) camera_from_world.linear()(i, j) = r(i, j);
    camera_from_world.translation()(i) = tvec.at<double>(i);
  }
  out.world_from_camera = camera_from_world.inverse();
}

}  // namespace

Calibration calibrate_extrinsics(const std::vector<TagDetection>& detections,
                                 const workspace::Board& board, const Intrinsics& intrinsics,
                                 const CalibrationOptions& options) {
  const std::map<int, const TagDetection*> seen = best_board_detections(detections, board);
  require_tags(seen, board, options);
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  Calibration out;
  out.intrinsics = intrinsics;
  for (const workspace::BoardTag& t : board.tags) {
    const auto it = seen.find(t.id);
    if (it == seen.end()) continue;
    const auto world = workspace::tag_corners(board, t);
    for (std::size_t k = 0; k < 4; ++k) {
      object.emplace_back(world[k].x(), world[k].y(), world[k].z());
      image.push_back(it->second->corners[k]);
    }
    out.tags_used.push_back(t.id);
  }
  std::sort(out.tags_used.begin(), out.tags_used.end());
  solve_pose(object, image, out);
  return out;
}

Calibration calibrate_extrinsics(const cv::Mat& colour, const workspace::Board& board,
                                 const Intrinsics& intrinsics, const CalibrationOptions& options) {
  const TagDetector detector;
  return calibrate_extrinsics(detector, colour, board, intrinsics, options);
}

Calibration calibrate_extrinsics(const TagDetector& detector, const cv::Mat& colour,
                                 const workspace::Board& board, const Intrinsics& intrinsics,
                                 const CalibrationOptions& options) {
  return calibrate_extrinsics(detector.detect(colour), board, intrinsics, options);
}

// ---- YAML -----------------------------------------------------------------------------------

void save_calibration(const std::filesystem::path& path, const Calibration& c) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::Comment(
      "armlab camera calibration. World frame: origin at the arm's base, +x right, +y away "
      "from the arm, +z up [m]; camera frame as OpenCV (x right, y down, z forward); pixel "
      "centres at integers.");
  e << YAML::BeginMap << YAML::Key << "calibration" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "intrinsics" << YAML::Value;
  detail::emit_intrinsics(e, c.intrinsics);
  e << YAML::Key << "world_from_camera" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  const Eigen::Matrix4d m = c.world_from_camera.matrix();
  for (int r = 0; r < 4; ++r)
    for (int col = 0; col < 4; ++col) e << m(r, col);
  e << YAML::EndSeq;
  e << YAML::Key << "reprojection_rms_px" << YAML::Value << c.reprojection_rms;
  e << YAML::Key << "tags_used" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (const int id : c.tags_used) e << id;
  e << YAML::EndSeq << YAML::EndMap << YAML::EndMap;
  std::ofstream out(path);
  out << e.c_str() << "\n";
  if (!out) throw IoError("calibration: cannot write " + path.string());
}

Calibration load_calibration(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError("calibration: cannot read " + path.string());
  std::stringstream text;
  text << in.rdbuf();
  return parse_calibration(text.str(), path.string());
}

namespace {

// world_from_camera: 16 finite numbers, row-major, a rigid transform. `field` names the
// element being read, for the caller's message when YAML throws.
Eigen::Matrix4d parse_world_from_camera(const YAML::Node& m, const std::string& where,
                                        std::string& field) {
  field = "world_from_camera";
  if (!m || !m.IsSequence() || m.size() != 16)
    throw ConfigError(where + field + ": expected 16 numbers (4x4 row-major)");
  Eigen::Matrix4d mat;
  for (int r = 0; r < 4; ++r) {
    for (int col = 0; col < 4; ++col) {
      const auto i = static_cast<std::size_t>(r * 4 + col);
      field = "world_from_camera[" + std::to_string(i) + "]";
      mat(r, col) = m[i].as<double>();
      if (!std::isfinite(mat(r, col))) {
        std::ostringstream msg;
        msg << where << field << ": " << mat(r, col) << " is not a finite number";
        throw ConfigError(msg.str());
      }
    }
  }
  field = "world_from_camera";
  // A rigid transform: its last row is 0 0 0 1.
  if ((mat.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) {
    std::ostringstream msg;
    msg << where << field << ": the last row is [" << mat(3, 0) << ", " << mat(3, 1) << ", "
        << mat(3, 2) << ", " << mat(3, 3) << "], a rigid transform's is [0, 0, 0, 1]";
    throw ConfigError(msg.str());
  }
  const Eigen::Matrix3d rot = mat.topLeftCorner<3, 3>();
  const double ortho = (rot.transpose() * rot - Eigen::Matrix3d::Identity()).norm();
  if (ortho > 1e-6 || rot.determinant() < 0)
    throw ConfigError(where + field + ": rotation is not orthonormal (|R^T R - I| = " +
                      std::to_string(ortho) + ")");
  return mat;
}

// tags_used (optional): a list of tag ids, each 0 or more, appended to `ids`.
void parse_tags_used(const YAML::Node& t, const std::string& where, std::string& field,
                     std::vector<int>& ids) {
  field = "tags_used";
  if (!t) return;
  if (!t.IsSequence()) throw ConfigError(where + field + ": expected a list of ids");
  for (const auto& id : t) {
    ids.push_back(id.as<int>());
    if (ids.back() < 0)
      throw ConfigError(where + field + ": " + std::to_string(ids.back()) +
                        " is not a tag id (0 or more)");
  }
}

}  // namespace

Calibration parse_calibration(const std::string& yaml_text, const std::string& source_name) {
  const std::string where = source_name + ": calibration.";
  std::string field = "calibration";
  try {
    const YAML::Node root = YAML::Load(yaml_text);
    refuse_repeated_keys(root, source_name);
    const YAML::Node c = root["calibration"];
    if (!c || !c.IsMap()) throw ConfigError(source_name + ": no 'calibration' map");
    Calibration out;
    out.intrinsics = detail::parse_intrinsics(c["intrinsics"], where + "intrinsics");
    out.world_from_camera.matrix() = parse_world_from_camera(c["world_from_camera"], where, field);
    field = "reprojection_rms_px";
    const YAML::Node rms = c["reprojection_rms_px"];
    if (!rms) throw ConfigError(where + field + ": missing");
    out.reprojection_rms = rms.as<double>();
    if (!(out.reprojection_rms >= 0) || !std::isfinite(out.reprojection_rms)) {
      std::ostringstream msg;
      msg << where << field << ": " << out.reprojection_rms
          << " px is not a finite error of 0 or more";
      throw ConfigError(msg.str());
    }
    parse_tags_used(c["tags_used"], where, field, out.tags_used);
    return out;
  } catch (const YAML::Exception& e) {
    throw ConfigError(where + field + ": " + valid_utf8(e.what()));
  }
}

// ---- bird's-eye view ------------------------------------------------------------------------

Eigen::Vector2d BirdsEye::to_world(const cv::Point2d& pixel) const {
  const double s = px_per_mm * 1e3;  // [px/m]
  return {x_min + (pixel.x + 0.5) / s, y_max - (pixel.y + 0.5) / s};
}

cv::Point2d BirdsEye::to_pixel(const Eigen::Vector2d& world) const {
  const double s = px_per_mm * 1e3;
  return {(world.x() - x_min) * s - 0.5, (y_max - world.y()) * s - 0.5};
}

BirdsEye birdseye(const Calibration& calibration, const workspace::Board& board, double px_per_mm) {
  if (!(px_per_mm > 0 && px_per_mm <= 20))
    throw Error("birdseye: scale " + std::to_string(px_per_mm) + " px/mm is outside (0, 20]");
  BirdsEye v;
  v.px_per_mm = px_per_mm;
  v.x_min = board.x_min;
  v.y_max = board.y_max;
  const double s = px_per_mm * 1e3;
  v.size = cv::Size(static_cast<int>(std::ceil((board.x_max - board.x_min) * s)),
                    static_cast<int>(std::ceil((board.y_max - board.y_min) * s)));
  // Plane point (x, y, 1) -> camera pixel: K [r1 r2 t] of camera_from_world.
  const Eigen::Isometry3d cw = calibration.world_from_camera.inverse();
  Eigen::Matrix3d plane;
  plane.col(0) = cw.linear().col(0);
  plane.col(1) = cw.linear().col(1);
  plane.col(2) = cw.translation();
  Eigen::Matrix3d k;
  k << calibration.intrinsics.fx, 0, calibration.intrinsics.cx, 0, calibration.intrinsics.fy,
      calibration.intrinsics.cy, 0, 0, 1;
  // Bird's-eye pixel -> plane point.
  Eigen::Matrix3d a;
  a << 1 / s, 0, v.x_min + 0.5 / s, 0, -1 / s, v.y_max - 0.5 / s, 0, 0, 1;
  const Eigen::Matrix3d camera_from_bird = k * plane * a;
  if (std::abs(camera_from_bird.determinant()) < 1e-30)
    throw Error("birdseye: the board plane is seen edge-on");
  Eigen::Matrix3d h = camera_from_bird.inverse();
  h /= h(2, 2);
  v.homography = to_cv(h);
  // The board's centre must lie in front of the camera.
  const Eigen::Vector3d centre((board.x_min + board.x_max) / 2, (board.y_min + board.y_max) / 2, 0);
  if ((cw * centre).z() <= 0) throw Error("birdseye: the board is behind the camera");
  return v;
}

cv::Mat warp_birdseye(const cv::Mat& colour, const BirdsEye& view) {
  cv::Mat out;
  cv::warpPerspective(colour, out, cv::Mat(view.homography), view.size, cv::INTER_LINEAR,
                      cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

}  // namespace armlab::host::vision
