// The twin's RGB-D camera renderer: config loading, the ray caster and the noise model.
// See camera.hpp for the conventions and the model.
#include "armlab/hil/camera.hpp"

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <apriltag/tagStandard41h12.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "armlab/common/error.hpp"
#include "armlab/common/yaml_reader.hpp"

#ifndef ARMLAB_CONFIG_DIR
#define ARMLAB_CONFIG_DIR "config"
#endif

namespace armlab::hil {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMinT = 1e-6;                    // [m] hits nearer than this are ignored
constexpr int kSub = 4;                           // supersampling grid per pixel edge
constexpr double kReferenceTemperature = 5000.0;  // [K] the camera's white balance
// The checkerboard's print near a square's edge: a finer grid than kSub, because its corners
// are what a calibration measures, to a few hundredths of a pixel (4 x 4 leaves 0.25 px
// corner errors where 8 x 8 leaves 0.16 px; none at all, 0.8 px).
constexpr int kTargetSub = 8;

// ---- config -----------------------------------------------------------------------------

std::array<std::uint8_t, 3> read_bgr(const YamlReader& r, const YAML::Node& node,
                                     const std::string& path, const std::string& key) {
  const std::vector<double> v = r.numbers(node, path, key);
  if (v.size() != 3) r.fail(YamlReader::join(path, key), "expected [b, g, r]");
  std::array<std::uint8_t, 3> out{};
  for (std::size_t i = 0; i < 3; ++i) {
    if (!(v[i] >= 0 && v[i] <= 255) || std::floor(v[i]) != v[i]) {
      std::ostringstream s;
      s << "channel " << v[i] << " is not an integer 0..255";
      r.fail(YamlReader::join(path, key), s.str());
    }
    out[i] = static_cast<std::uint8_t>(v[i]);
  }
  return out;
}

bool read_bool(const YamlReader& r, const YAML::Node& node, const std::string& path,
               const std::string& key) {
  const YAML::Node n = r.child(node, path, key);
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    r.fail(YamlReader::join(path, key), r.text(n) + " is not true or false");
  }
}

Eigen::Vector3d to_vec(const std::array<double, 3>& a) {
  return {a[0], a[1], a[2]};
}

// ---- noise ------------------------------------------------------------------------------

constexpr std::uint64_t mix64(std::uint64_t z) noexcept {  // splitmix64's finaliser
  z += 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// 4096 equiprobable standard-normal quantiles (unit variance), indexed by 12 random bits.
const std::array<float, 4096>& gaussian_table() {
  static const std::array<float, 4096> table = [] {
    std::array<float, 4096> t{};
    double sum_sq = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      const double p = (static_cast<double>(i) + 0.5) / static_cast<double>(t.size());
      // Solve 0.5 erfc(-x / sqrt 2) = p by bisection.
      double lo = -6, hi = 6;
      for (int k = 0; k < 60; ++k) {
        const double mid = 0.5 * (lo + hi);
        (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
      }
      const double x = 0.5 * (lo + hi);
      t[i] = static_cast<float>(x);
      sum_sq += x * x;
    }
    const double scale = 1.0 / std::sqrt(sum_sq / static_cast<double>(t.size()));
    for (float& x : t) x = static_cast<float>(x * scale);
    return t;
  }();
  return table;
}

// Uniform in [0, 1) from a counter, the same on every platform (the std:: distributions
// are not specified bit for bit): the checkerboard poses are a function of the seed alone.
double unit_draw(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) noexcept {
  const std::uint64_t z = mix64(mix64(seed) ^ mix64(stream * 0xD1B54A32D192ED03ULL + index));
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

// Relative spectral radiance of a black body at temperature t [K], wavelength l [m].
double planck(double l, double t) {
  constexpr double kC2 = 1.438776877e-2;  // [m K] second radiation constant hc/k
  return 1.0 / (std::pow(l, 5) * (std::exp(kC2 / (l * t)) - 1.0));
}

// ---- geometry helpers ---------------------------------------------------------------------

// Ray interval with a slab lo <= o + t d <= hi along one axis; the entering side's sign.
struct Interval {
  double t0 = -kInf, t1 = kInf;
  Eigen::Vector3d n0 = Eigen::Vector3d::Zero();  // outward normal where the ray enters
  int face0 = -1;
  [[nodiscard]] bool empty() const noexcept { return !(t0 <= t1); }
};

bool clip_slab(Interval& in, int axis, double o, double d, double lo, double hi) noexcept {
  if (std::abs(d) < 1e-15) return o >= lo && o <= hi;
  double ta = (lo - o) / d, tb = (hi - o) / d;
  int face = axis * 2;  // -axis face
  double sign = -1;
  if (ta > tb) {
    std::swap(ta, tb);
    face += 1;
    sign = 1;
  }
  if (ta > in.t0) {
    in.t0 = ta;
    in.n0 = Eigen::Vector3d::Zero();
    in.n0[axis] = sign;
    in.face0 = face;
  }
  in.t1 = std::min(in.t1, tb);
  return !in.empty();
}

// Interval of the ray inside an infinite circular cylinder; axis along `axis` (1: y, 2: z)
// through (ca, cb) in the other two coordinates (a, b) = (x, z) or (x, y).
bool cylinder_interval(const Eigen::Vector3d& o, const Eigen::Vector3d& d, int axis, double ca,
                       double cb, double radius, double& t0, double& t1) noexcept {
  const int ia = 0, ib = axis == 1 ? 2 : 1;
  const double oa = o[ia] - ca, ob = o[ib] - cb;
  const double a = d[ia] * d[ia] + d[ib] * d[ib];
  const double b = 2 * (oa * d[ia] + ob * d[ib]);
  const double c = oa * oa + ob * ob - radius * radius;
  if (a < 1e-18) {
    if (c > 0) return false;
    t0 = -kInf, t1 = kInf;
    return true;
  }
  const double disc = b * b - 4 * a * c;
  if (disc < 0) return false;
  const double s = std::sqrt(disc);
  t0 = (-b - s) / (2 * a);
  t1 = (-b + s) / (2 * a);
  return true;
}

Eigen::Vector3d cylinder_normal(const Eigen::Vector3d& p, int axis, double ca, double cb) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  if (axis == 1) {
    n.x() = p.x() - ca, n.z() = p.z() - cb;
  } else {
    n.x() = p.x() - ca, n.y() = p.y() - cb;
  }
  return n.normalized();
}

// Intersects a convex interval with a cylinder interval; face id for the curved surface.
bool clip_cylinder(Interval& in, const Eigen::Vector3d& o, const Eigen::Vector3d& d, int axis,
                   double ca, double cb, double radius, int face) {
  double t0 = 0, t1 = 0;
  if (!cylinder_interval(o, d, axis, ca, cb, radius, t0, t1)) return false;
  if (t0 > in.t0) {
    in.t0 = t0;
    in.n0 = cylinder_normal(o + t0 * d, axis, ca, cb);
    in.face0 = face;
  }
  in.t1 = std::min(in.t1, t1);
  return !in.empty();
}

// Share of the interval [x - h, x + h] inside [lo, hi] (a box filter's coverage).
inline double coverage(double x, double h, double lo, double hi) noexcept {
  if (x - h >= lo && x + h <= hi) return 1.0;
  if (x + h <= lo || x - h >= hi) return 0.0;
  return (std::min(x + h, hi) - std::max(x - h, lo)) / (2 * h);
}

// Nearest integer of q (|q| well inside the range of long), without a libm call.
inline double nearest(double q) noexcept {
  return static_cast<double>(static_cast<long>(q >= 0 ? q + 0.5 : q - 0.5));
}

// The arm's finishes (8-bit BGR).
std::array<std::uint8_t, 3> part_bgr(Solid::Part part) noexcept {
  switch (part) {
    case Solid::Part::kServo:
      return {30, 30, 32};  // servos, base
    case Solid::Part::kLink:
      return {44, 44, 48};  // black anodised frame
    case Solid::Part::kFinger:
      return {72, 70, 70};  // finger pads
  }
  return {44, 44, 48};
}

Eigen::Vector3f to_float(const std::array<std::uint8_t, 3>& c) {
  return {static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2])};
}

}  // namespace

// ---- configuration ------------------------------------------------------------------------

CameraConfig parse_camera_config(const std::string& yaml_text, const std::string& source_name) {
  const YamlReader r(source_name);
  const YAML::Node root = parse_yaml(yaml_text, source_name);
  CameraConfig c;
  c.source = source_name;

  const YAML::Node cam = r.child(root, "", "camera");
  c.intrinsics.width = static_cast<int>(r.integer(cam, "camera", "width", 16, 8192));
  c.intrinsics.height = static_cast<int>(r.integer(cam, "camera", "height", 16, 8192));
  c.fps = r.number_in(cam, "camera", "fps", 1, 1000);
  const YAML::Node in = r.child(cam, "camera", "intrinsics");
  c.intrinsics.fx = r.number_in(in, "camera.intrinsics", "fx", 1, 1e5);
  c.intrinsics.fy = r.number_in(in, "camera.intrinsics", "fy", 1, 1e5);
  c.intrinsics.cx = r.number_in(in, "camera.intrinsics", "cx", 0, c.intrinsics.width);
  c.intrinsics.cy = r.number_in(in, "camera.intrinsics", "cy", 0, c.intrinsics.height);
  if (YamlReader::has(cam, "distortion")) {
    const std::vector<double> d = r.numbers(cam, "camera", "distortion");
    if (d.size() != 5) {
      r.fail("camera.distortion",
             "expected [k1, k2, p1, p2, k3], got " + std::to_string(d.size()) + " numbers");
    }
    for (std::size_t i = 0; i < 5; ++i) {
      if (std::abs(d[i]) > 10) {
        std::ostringstream s;
        s << "coefficient " << i << " = " << d[i] << " is outside -10..10";
        r.fail("camera.distortion", s.str());
      }
      c.intrinsics.distortion[i] = d[i];
    }
  }
  const auto range = r.interval(cam, "camera", "depth_range");
  if (range[0] <= 0)
    r.fail("camera.depth_range", "min " + std::to_string(range[0]) + " must be > 0");
  c.depth_min = range[0], c.depth_max = range[1];
  if (c.depth_max * 1000 > 65535) r.fail("camera.depth_range", "max exceeds 65.535 m (uint16 mm)");

  const YAML::Node pose = r.child(cam, "camera", "pose");
  const Eigen::Vector3d position = to_vec(r.vec3(pose, "camera.pose", "position"));
  const Eigen::Vector3d target = to_vec(r.vec3(pose, "camera.pose", "look_at"));
  const double roll = r.number_in(pose, "camera.pose", "roll", -kPi, kPi);
  if ((target - position).norm() < 1e-3) r.fail("camera.pose.look_at", "equals the position");
  if (std::abs((target - position).normalized().y()) > 0.999)
    r.fail("camera.pose.look_at", "the optical axis must not be parallel to world y");
  c.world_from_camera = look_at_pose(position, target, roll);

  const YAML::Node env = r.child(root, "", "environment");
  c.table_bgr = read_bgr(r, env, "environment", "table_bgr");
  c.base_plate_bgr = read_bgr(r, env, "environment", "base_plate_bgr");
  c.tag_white_bgr = read_bgr(r, env, "environment", "tag_white_bgr");
  c.tag_black_bgr = read_bgr(r, env, "environment", "tag_black_bgr");

  const YAML::Node li = r.child(root, "", "lighting");
  LightingConfig& l = c.lighting;
  l.brightness = r.number_in(li, "lighting", "brightness", 0.2, 3.0);
  l.colour_temperature = r.number_in(li, "lighting", "colour_temperature", 2500, 10000);
  l.white_balance_residual = r.number_in(li, "lighting", "white_balance_residual", 0, 1);
  l.ambient = r.number_in(li, "lighting", "ambient", 0, 2);
  l.directional = r.number_in(li, "lighting", "directional", 0, 2);
  if (l.ambient + l.directional <= 0) r.fail("lighting", "ambient + directional must be > 0");
  l.direction = to_vec(r.vec3(li, "lighting", "direction"));
  if (l.direction.norm() < 1e-9) r.fail("lighting.direction", "must not be zero");
  if (l.direction.z() <= 0) r.fail("lighting.direction", "must point up (z > 0), toward the light");
  l.direction.normalize();
  l.vignette = r.number_in(li, "lighting", "vignette", 0, 0.8);

  const YAML::Node no = r.child(root, "", "noise");
  NoiseConfig& n = c.noise;
  n.enabled = read_bool(r, no, "noise", "enabled");
  n.seed = static_cast<std::uint64_t>(r.integer(no, "noise", "seed", 0, (1LL << 62)));
  n.colour_sigma = r.number_in(no, "noise", "colour_sigma", 0, 50);
  const YAML::Node ds = r.child(no, "noise", "depth_sigma");
  n.depth_sigma_base = r.number_in(ds, "noise.depth_sigma", "base", 0, 0.1);
  n.depth_sigma_per_m = r.number_in(ds, "noise.depth_sigma", "per_m", 0, 0.1);
  n.edge_threshold = r.number_in(no, "noise", "edge_threshold", 0.001, 1);
  n.edge_dropout = r.number_in(no, "noise", "edge_dropout", 0, 1);
  n.random_dropout = r.number_in(no, "noise", "random_dropout", 0, 1);
  return c;
}

CameraConfig load_camera_config(const std::filesystem::path& path) {
  return parse_camera_config(read_config_file(path, "camera description"), path.string());
}

std::filesystem::path default_camera_config_path() {
  return std::filesystem::path(ARMLAB_CONFIG_DIR) / "camera.yaml";
}

std::optional<Eigen::Vector2d> project_point(const CameraConfig& camera,
                                             const Eigen::Vector3d& world) {
  const Eigen::Vector3d p = camera.world_from_camera.inverse() * world;
  if (p.z() <= 1e-9) return std::nullopt;
  return camera::to_pixel(camera.intrinsics, p.x() / p.z(), p.y() / p.z());
}

// ---- checkerboard target ------------------------------------------------------------------

std::vector<Eigen::Vector3d> Checkerboard::inner_corners() const {
  std::vector<Eigen::Vector3d> out;
  out.reserve(static_cast<std::size_t>(std::max(0, inner_cols * inner_rows)));
  for (int j = 0; j < inner_rows; ++j) {
    for (int i = 0; i < inner_cols; ++i)
      out.push_back(world_from_board * Eigen::Vector3d(i * square, j * square, 0.0));
  }
  return out;
}

void validate(const Checkerboard& t) {
  const auto fail = [](const std::string& field, double value, const std::string& rule) {
    std::ostringstream s;
    s << "checkerboard: " << field << " " << value << " " << rule;
    throw ConfigError(s.str());
  };
  if (t.inner_cols < 2 || t.inner_cols > 64) fail("inner_cols", t.inner_cols, "is outside 2..64");
  if (t.inner_rows < 2 || t.inner_rows > 64) fail("inner_rows", t.inner_rows, "is outside 2..64");
  if (!(t.square >= 0.002 && t.square <= 0.5)) fail("square", t.square, "m is outside 0.002..0.5");
  if (!(t.margin >= 0 && t.margin <= 1)) fail("margin", t.margin, "m is outside 0..1");
  if (!(t.thickness >= 0.0001 && t.thickness <= 0.1))
    fail("thickness", t.thickness, "m is outside 0.0001..0.1");
  const Eigen::Matrix3d r = t.world_from_board.linear();
  const double ortho = (r.transpose() * r - Eigen::Matrix3d::Identity()).norm();
  if (!(ortho <= 1e-6) || !(r.determinant() > 0))
    fail("world_from_board: |R^T R - I| =", ortho, "(a proper rotation needs <= 1e-6, det > 0)");
}

std::vector<Eigen::Isometry3d> checkerboard_poses(const CameraConfig& camera,
                                                  const Checkerboard& target, std::size_t count,
                                                  std::uint64_t seed) {
  validate(target);
  constexpr double kNear = 0.35, kFar = 0.8;          // [m] z-depth of the board's centre
  constexpr double kMaxTilt = 40.0 * kPi / 180.0;     // [rad] about the camera's x and y
  constexpr double kMaxOblique = 60.0 * kPi / 180.0;  // [rad] print normal vs line of sight
  // Corner cells: [m] nearest depth, [rad] tilt about x and y, turn off square.
  constexpr double kCornerNear = 0.6, kCornerTilt = 30.0 * kPi / 180.0;
  constexpr double kMaxCornerSpin = 8.0 * kPi / 180.0;
  constexpr double kEdge = 8.0;              // [px] checker to the image border
  constexpr double kAbovePlane = 0.005;      // [m] plate above the world's z = 0
  constexpr std::uint64_t kAttempts = 1000;  // draws per pose before giving up
  const Intrinsics& k = camera.intrinsics;
  const double s = target.square;
  const double x0 = -s, x1 = target.inner_cols * s, y0 = -s, y1 = target.inner_rows * s;
  // The checker's outline, sampled along its edges: under distortion an edge's extreme
  // pixel need not be at a corner.
  std::vector<Eigen::Vector3d> outline;
  constexpr int kPerEdge = 8;
  for (int i = 0; i < kPerEdge; ++i) {
    const double f = static_cast<double>(i) / kPerEdge;
    outline.emplace_back(x0 + f * (x1 - x0), y0, 0.0);
    outline.emplace_back(x1, y0 + f * (y1 - y0), 0.0);
    outline.emplace_back(x1 - f * (x1 - x0), y1, 0.0);
    outline.emplace_back(x0, y1 - f * (y1 - y0), 0.0);
  }
  std::array<Eigen::Vector3d, 8> plate;  // the plate's corners, board frame
  for (std::size_t i = 0; i < 8; ++i) {
    plate[i] = {(i & 1) ? x1 + target.margin : x0 - target.margin,
                (i & 2) ? y1 + target.margin : y0 - target.margin,
                (i & 4) ? target.thickness : 0.0};
  }
  const Eigen::Vector3d centre_b((x0 + x1) / 2, (y0 + y1) / 2, 0.0);
  const double w = camera.intrinsics.width, h = camera.intrinsics.height;
  const double umin = kEdge, umax = w - 1 - kEdge, vmin = kEdge, vmax = h - 1 - kEdge;

  std::vector<Eigen::Isometry3d> out;
  out.reserve(count);
  for (std::size_t n = 0; n < count; ++n) {
    const int cell = static_cast<int>(n % 9);  // image cells in turn, row-major 3 x 3
    bool found = false;
    for (std::uint64_t attempt = 0; attempt < kAttempts && !found; ++attempt) {
      const std::uint64_t stream = static_cast<std::uint64_t>(n) * kAttempts + attempt;
      const auto draw = [&](std::uint64_t j) { return unit_draw(seed, stream, j); };
      // In a corner cell the board is far, little tilted and turned within a few degrees of
      // a multiple of 90 deg, so that its own corner (not a side of it) and small squares go
      // into the image's corner, where the distortion is largest; elsewhere it turns anywhere.
      const bool corner_cell = cell != 1 && cell != 3 && cell != 4 && cell != 5 && cell != 7;
      const double closest = corner_cell ? kCornerNear : kNear;
      const double depth = closest + (kFar - closest) * draw(0);
      const double tilt = corner_cell ? kCornerTilt : kMaxTilt;
      const double spin =
          corner_cell ? std::floor(4 * draw(3)) * kPi / 2 + (2 * draw(6) - 1) * kMaxCornerSpin
                      : (2 * draw(3) - 1) * kPi;
      const Eigen::Matrix3d rot =
          (Eigen::AngleAxisd((2 * draw(1) - 1) * tilt, Eigen::Vector3d::UnitX()) *
           Eigen::AngleAxisd((2 * draw(2) - 1) * tilt, Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(spin, Eigen::Vector3d::UnitZ()))
              .toRotationMatrix();
      // Aim the centre at the cell's outer border (the image's corner in a corner cell, a
      // random point of the image's edge in an edge cell, anywhere in the middle cell;
      // pinhole), then slide the board sideways at constant depth until its distorted outline
      // is inside the image: it ends up against the image's edges.
      const auto aim = [&](int index, double size, double r) {
        return index == 1 ? size * (1 + r) / 3 - 0.5 : (index == 0 ? -0.5 : size - 0.5);
      };
      const double u = aim(cell % 3, w, draw(4)), v = aim(cell / 3, h, draw(5));
      Eigen::Vector3d centre_c((u - k.cx) / k.fx * depth, (v - k.cy) / k.fy * depth, depth);
      bool fits = false;
      for (int push = 0; push < 30; ++push) {
        double lo_u = kInf, hi_u = -kInf, lo_v = kInf, hi_v = -kInf;
        bool in_front = true;
        for (const Eigen::Vector3d& q : outline) {
          const Eigen::Vector3d pc = rot * (q - centre_b) + centre_c;
          if (pc.z() < 0.05) {
            in_front = false;
            break;
          }
          const Eigen::Vector2d px = camera::to_pixel(k, pc.x() / pc.z(), pc.y() / pc.z());
          lo_u = std::min(lo_u, px.x()), hi_u = std::max(hi_u, px.x());
          lo_v = std::min(lo_v, px.y()), hi_v = std::max(hi_v, px.y());
        }
        if (!in_front || hi_u - lo_u > umax - umin || hi_v - lo_v > vmax - vmin) break;
        const double du = lo_u < umin ? umin - lo_u : (hi_u > umax ? umax - hi_u : 0.0);
        const double dv = lo_v < vmin ? vmin - lo_v : (hi_v > vmax ? vmax - hi_v : 0.0);
        if (du == 0 && dv == 0) {
          fits = true;
          break;
        }
        // 10 % beyond the overflow: converges whether distortion magnifies or shrinks there.
        centre_c.x() += 1.1 * du / k.fx * depth;
        centre_c.y() += 1.1 * dv / k.fy * depth;
      }
      if (!fits) continue;
      // The plate's z points into it: along the line of sight when the print faces the camera.
      if (rot.col(2).dot(centre_c.normalized()) < std::cos(kMaxOblique)) continue;
      Eigen::Isometry3d camera_from_board = Eigen::Isometry3d::Identity();
      camera_from_board.linear() = rot;
      camera_from_board.translation() = centre_c - rot * centre_b;
      const Eigen::Isometry3d world_from_board = camera.world_from_camera * camera_from_board;
      const bool clear = std::all_of(plate.begin(), plate.end(), [&](const Eigen::Vector3d& q) {
        return (world_from_board * q).z() > kAbovePlane &&
               (camera_from_board * q).z() > camera.depth_min;
      });
      if (!clear) continue;
      out.push_back(world_from_board);
      found = true;
    }
    if (!found) {
      std::ostringstream m;
      m << "checkerboard poses: no pose of a " << x1 - x0 << " x " << y1 - y0
        << " m checker fits the " << camera.intrinsics.width << "x" << camera.intrinsics.height
        << " image at " << kNear << ".." << kFar << " m (view " << n << ", " << kAttempts
        << " draws)";
      throw Error(m.str());
    }
  }
  return out;
}

// ---- renderer -----------------------------------------------------------------------------

CameraRenderer::CameraRenderer(CameraConfig config, Board board)
    : config_(std::move(config)), board_(std::move(board)) {
  camera_from_world_ = config_.world_from_camera.inverse();
  world_rot_cam_ = config_.world_from_camera.linear();
  centre_ = config_.world_from_camera.translation();
  inv_fx_ = 1.0 / config_.intrinsics.fx;
  table_f_ = to_float(config_.table_bgr);
  surface_f_ = to_float(board_.surface_bgr);
  grid_f_ = to_float(board_.grid_bgr);
  plate_f_ = to_float(config_.base_plate_bgr);
  white_f_ = to_float(config_.tag_white_bgr);
  black_f_ = to_float(config_.tag_black_bgr);
  inv_fy_ = 1.0 / config_.intrinsics.fy;
  set_lighting(config_.lighting);
  (void)gaussian_table();

  const int w = config_.intrinsics.width, h = config_.intrinsics.height;
  const Intrinsics& k = config_.intrinsics;
  if (k.distorted()) {
    // Normalised, undistorted coordinates at every pixel centre, one pixel of margin.
    rays_.resize(static_cast<std::size_t>(w + 2) * static_cast<std::size_t>(h + 2));
    for (int row = -1; row <= h; ++row) {
      for (int col = -1; col <= w; ++col) {
        const Eigen::Vector2d n = camera::to_normalised(k, col, row);
        rays_[static_cast<std::size_t>(row + 1) * static_cast<std::size_t>(w + 2) +
              static_cast<std::size_t>(col + 1)] = {static_cast<float>(n.x()),
                                                    static_cast<float>(n.y())};
      }
    }
  }

  // Tag bitmaps, as libapriltag draws (and decodes) them.
  apriltag_family_t* family = tagStandard41h12_create();
  const int total = family->total_width, border = family->width_at_border;
  const std::uint32_t ncodes = family->ncodes;
  for (const BoardTag& bt : board_.tags) {
    if (bt.id < 0 || static_cast<std::uint32_t>(bt.id) >= ncodes || total != 9) {
      tagStandard41h12_destroy(family);
      throw ConfigError("board: tag id " + std::to_string(bt.id) + " is not in " +
                        board_.tag_family);
    }
    image_u8_t* im = apriltag_to_image(family, bt.id);
    Tag t;
    t.centre = bt.centre;
    t.cos_yaw = std::cos(bt.yaw), t.sin_yaw = std::sin(bt.yaw);
    t.cell = board_.tag_size / border;
    t.paper_half = (total / 2.0 + 1.0) * t.cell;  // one cell of white paper around
    for (int y = 0; y < 9; ++y) {
      for (int x = 0; x < 9; ++x) {
        t.white[static_cast<std::size_t>(y * 9 + x)] = im->buf[y * im->stride + x] > 127 ? 1 : 0;
      }
    }
    image_u8_destroy(im);
    std::vector<Eigen::Vector3d> corners;
    for (const double sx : {-1.0, 1.0}) {
      for (const double sy : {-1.0, 1.0}) {
        const double lx = sx * t.paper_half, ly = sy * t.paper_half;
        corners.emplace_back(t.centre.x() + t.cos_yaw * lx - t.sin_yaw * ly,
                             t.centre.y() + t.sin_yaw * lx + t.cos_yaw * ly, 0.0);
      }
    }
    screen_rect(corners, t.x0, t.y0, t.x1, t.y1);
    tags_.push_back(t);
  }
  tagStandard41h12_destroy(family);
}

void CameraRenderer::set_lighting(const LightingConfig& lighting) {
  const auto fail = [](const std::string& what, double v) {
    std::ostringstream s;
    s << "lighting: " << what << " " << v << " is out of range";
    throw ConfigError(s.str());
  };
  if (!(lighting.brightness > 0 && lighting.brightness <= 10))
    fail("brightness", lighting.brightness);
  if (!(lighting.colour_temperature >= 1000 && lighting.colour_temperature <= 40000))
    fail("colour_temperature [K]", lighting.colour_temperature);
  if (!(lighting.white_balance_residual >= 0 && lighting.white_balance_residual <= 1))
    fail("white_balance_residual", lighting.white_balance_residual);
  if (!(lighting.ambient >= 0) || !(lighting.directional >= 0)) fail("ambient", lighting.ambient);
  if (!(lighting.direction.z() > 0)) fail("direction.z (must be > 0)", lighting.direction.z());
  if (!(lighting.ambient + lighting.directional * lighting.direction.normalized().z() > 0))
    fail("ambient + directional", lighting.ambient + lighting.directional);
  if (!(lighting.vignette >= 0 && lighting.vignette <= 0.8)) fail("vignette", lighting.vignette);
  config_.lighting = lighting;
  const LightingConfig& l = config_.lighting;
  light_dir_ = l.direction.normalized();
  shade_norm_ = 1.0 / (l.ambient + l.directional * std::max(0.0, light_dir_.z()));
  // White balance: black-body radiance at representative wavelengths of the B, G, R
  // filters against the 5000 K reference, normalised to green.
  const std::array<double, 3> wavelength{460e-9, 540e-9, 610e-9};
  std::array<double, 3> g{};
  for (std::size_t i = 0; i < 3; ++i) {
    g[i] =
        planck(wavelength[i], l.colour_temperature) / planck(wavelength[i], kReferenceTemperature);
  }
  for (std::size_t i = 0; i < 3; ++i) {
    light_gain_[static_cast<Eigen::Index>(i)] =
        static_cast<float>(l.brightness * std::pow(g[i] / g[1], l.white_balance_residual));
  }
}

std::optional<Eigen::Vector2d> CameraRenderer::project(const Eigen::Vector3d& world) const {
  const Eigen::Vector3d p = camera_from_world_ * world;
  if (p.z() <= 1e-9) return std::nullopt;
  return camera::to_pixel(config_.intrinsics, p.x() / p.z(), p.y() / p.z());
}

std::array<Eigen::Vector3d, 4> CameraRenderer::tag_corners(std::size_t index) const {
  return workspace::tag_corners(board_, board_.tags.at(index));
}

void CameraRenderer::screen_rect(std::span<const Eigen::Vector3d> world_points, int& x0, int& y0,
                                 int& x1, int& y1) const {
  double umin = kInf, vmin = kInf, umax = -kInf, vmax = -kInf;
  bool all_in_front = true;
  for (const Eigen::Vector3d& p : world_points) {
    const Eigen::Vector3d pc = camera_from_world_ * p;
    if (pc.z() < 0.02) {
      all_in_front = false;
      break;
    }
    const auto px = project(p);
    umin = std::min(umin, px->x()), umax = std::max(umax, px->x());
    vmin = std::min(vmin, px->y()), vmax = std::max(vmax, px->y());
  }
  const int w = config_.intrinsics.width, h = config_.intrinsics.height;
  if (!all_in_front) {
    x0 = 0, y0 = 0, x1 = w - 1, y1 = h - 1;
    return;
  }
  constexpr double kPad = 2.0;  // [px] for the curvature of distorted edges and rounding
  const double lim = 1e6;
  x0 = static_cast<int>(std::clamp(std::floor(umin - kPad), 0.0, lim));
  y0 = static_cast<int>(std::clamp(std::floor(vmin - kPad), 0.0, lim));
  x1 = static_cast<int>(std::clamp(std::ceil(umax + kPad), -1.0, static_cast<double>(w - 1)));
  y1 = static_cast<int>(std::clamp(std::ceil(vmax + kPad), -1.0, static_cast<double>(h - 1)));
  if (umax + kPad < 0) x1 = -1;
  if (vmax + kPad < 0) y1 = -1;
}

Eigen::Vector2d CameraRenderer::ray_at(double u, double v) const noexcept {
  const Intrinsics& k = config_.intrinsics;
  if (rays_.empty()) return {(u - k.cx) * inv_fx_, (v - k.cy) * inv_fy_};
  // Bilinear between the table's pixel centres (u, v within [-1, width] x [-1, height]).
  const double fu = std::clamp(u + 1.0, 0.0, config_.intrinsics.width + 0.999);
  const double fv = std::clamp(v + 1.0, 0.0, config_.intrinsics.height + 0.999);
  const int iu = std::min(static_cast<int>(fu), config_.intrinsics.width);
  const int iv = std::min(static_cast<int>(fv), config_.intrinsics.height);
  const float au = static_cast<float>(fu - iu), av = static_cast<float>(fv - iv);
  const std::size_t stride = static_cast<std::size_t>(config_.intrinsics.width + 2);
  const std::size_t i = static_cast<std::size_t>(iv) * stride + static_cast<std::size_t>(iu);
  const Eigen::Vector2f top = (1 - au) * rays_[i] + au * rays_[i + 1];
  const Eigen::Vector2f bottom = (1 - au) * rays_[i + stride] + au * rays_[i + stride + 1];
  return ((1 - av) * top + av * bottom).cast<double>();
}

void CameraRenderer::add_primitive(Kind kind, const Eigen::Isometry3d& pose,
                                   const Eigen::Vector3d& half,
                                   const std::array<std::uint8_t, 3>& bgr) {
  const Eigen::Matrix3d& wc = world_rot_cam_;
  Primitive p;
  p.kind = kind;
  p.half = half;
  p.world_from_body = pose.linear();
  const Eigen::Matrix3d bw = pose.linear().transpose();
  p.body_from_cam = bw * wc;
  p.origin = bw * (centre_ - pose.translation());
  p.paint = to_float(bgr);
  std::array<Eigen::Vector3d, 8> corners;
  for (std::size_t i = 0; i < 8; ++i) {
    const Eigen::Vector3d s((i & 1) ? 1.0 : -1.0, (i & 2) ? 1.0 : -1.0, (i & 4) ? 1.0 : -1.0);
    corners[i] = pose * Eigen::Vector3d(half.cwiseProduct(s));
  }
  screen_rect(corners, p.x0, p.y0, p.x1, p.y1);
  if (p.x1 >= p.x0 && p.y1 >= p.y0) prims_.push_back(p);
}

void CameraRenderer::build_primitives(std::span<const Block> blocks, std::span<const Solid> arm) {
  prims_.clear();
  const auto add = [this](Kind kind, const Eigen::Isometry3d& pose, const Eigen::Vector3d& half,
                          const std::array<std::uint8_t, 3>& bgr) {
    add_primitive(kind, pose, half, bgr);
  };
  for (const Block& b : blocks) {
    Kind kind = Kind::kBox;
    switch (b.shape) {
      case Shape::kCube:
        kind = Kind::kBox;
        break;
      case Shape::kCylinder:
        kind = Kind::kCylinder;
        break;
      case Shape::kSemicircle:
        kind = Kind::kSemicircle;
        break;
      case Shape::kArch:
        kind = Kind::kArch;
        break;
    }
    add(kind, b.pose, b.half_extents(), paint_bgr(b.colour));
  }
  for (const Solid& s : arm) add(Kind::kBox, s.pose, s.half_extents, part_bgr(s.part));
}

bool CameraRenderer::cast(const Primitive& p, const Eigen::Vector3d& dir_cam,
                          Hit& hit) const noexcept {
  const Eigen::Vector3d d = p.body_from_cam * dir_cam;
  const Eigen::Vector3d& o = p.origin;
  const Eigen::Vector3d& h = p.half;
  Interval in;
  switch (p.kind) {
    case Kind::kBox:
    case Kind::kTarget:
      if (!clip_slab(in, 0, o.x(), d.x(), -h.x(), h.x())) return false;
      if (!clip_slab(in, 1, o.y(), d.y(), -h.y(), h.y())) return false;
      if (!clip_slab(in, 2, o.z(), d.z(), -h.z(), h.z())) return false;
      break;
    case Kind::kCylinder:
      if (!clip_slab(in, 2, o.z(), d.z(), -h.z(), h.z())) return false;
      if (!clip_cylinder(in, o, d, 2, 0, 0, h.x(), 6)) return false;
      break;
    case Kind::kSemicircle:  // the flat face at y = -h.y, the axis on it, radius h.x
      if (!clip_slab(in, 2, o.z(), d.z(), -h.z(), h.z())) return false;
      if (!clip_slab(in, 1, o.y(), d.y(), -h.y(), kInf)) return false;
      if (!clip_cylinder(in, o, d, 2, 0, -h.y(), h.x(), 6)) return false;
      break;
    case Kind::kArch: {  // box minus a tunnel along y: axis at (x 0, z -h.z), radius h.z / 2
      if (!clip_slab(in, 0, o.x(), d.x(), -h.x(), h.x())) return false;
      if (!clip_slab(in, 1, o.y(), d.y(), -h.y(), h.y())) return false;
      if (!clip_slab(in, 2, o.z(), d.z(), -h.z(), h.z())) return false;
      double b0 = 0, b1 = 0;
      const double radius = h.z() / 2;
      if (cylinder_interval(o, d, 1, 0, -h.z(), radius, b0, b1) && b0 <= in.t0 && b1 > in.t0) {
        // Entering the box inside the tunnel: the first surface is the tunnel's wall.
        if (b1 >= in.t1) return false;
        in.t0 = b1;
        in.n0 = -cylinder_normal(o + b1 * d, 1, 0, -h.z());
        in.face0 = 6;
      }
      break;
    }
  }
  if (in.t0 < kMinT) return false;
  hit.t = in.t0;
  hit.face = in.face0;
  hit.normal = in.n0;
  return true;
}

double CameraRenderer::lambert(const Primitive& p,
                               const Eigen::Vector3d& normal_body) const noexcept {
  const Eigen::Vector3d n = p.world_from_body * normal_body;
  const LightingConfig& l = config_.lighting;
  return (l.ambient + l.directional * std::max(0.0, n.dot(light_dir_))) * shade_norm_;
}

Eigen::Vector3f CameraRenderer::shade(const Primitive& p,
                                      const Eigen::Vector3d& normal_body) const noexcept {
  return p.paint * static_cast<float>(lambert(p, normal_body));
}

Eigen::Vector3f CameraRenderer::board_colour(double x, double y, double hx,
                                             double hy) const noexcept {
  const Board& b = board_;
  const double on_board = coverage(x, hx, b.x_min, b.x_max) * coverage(y, hy, b.y_min, b.y_max);
  if (on_board <= 0) return table_f_;
  const double half_line = b.grid_line_width / 2;
  const double inv_grid = 1.0 / b.grid;
  const double gx = nearest(x * inv_grid) * b.grid, gy = nearest(y * inv_grid) * b.grid;
  const double cx = coverage(x, hx, gx - half_line, gx + half_line);
  const double cy = coverage(y, hy, gy - half_line, gy + half_line);
  const double grid = cx + cy - cx * cy;
  const double plate =
      coverage(x, hx, b.base_x_min, b.base_x_max) * coverage(y, hy, b.base_y_min, b.base_y_max);
  Eigen::Vector3f surface = surface_f_;
  if (grid > 0) surface += static_cast<float>(grid) * (grid_f_ - surface);
  if (plate > 0) surface += static_cast<float>(plate) * (plate_f_ - surface);
  if (on_board >= 1) return surface;
  return static_cast<float>(on_board) * surface + static_cast<float>(1 - on_board) * table_f_;
}

Eigen::Vector3f CameraRenderer::board_point(double x, double y) const noexcept {
  for (const Tag& t : tags_) {
    const double dx = x - t.centre.x(), dy = y - t.centre.y();
    const double lx = t.cos_yaw * dx + t.sin_yaw * dy, ly = -t.sin_yaw * dx + t.cos_yaw * dy;
    if (std::abs(lx) >= t.paper_half || std::abs(ly) >= t.paper_half) continue;
    // Cells -1 and 9 are the paper margin; the arguments stay positive, so casts floor.
    const int col = static_cast<int>(lx / t.cell + 5.5) - 1;
    const int row = static_cast<int>(-ly / t.cell + 5.5) - 1;
    if (col < 0 || col > 8 || row < 0 || row > 8) return white_f_;
    return t.white[static_cast<std::size_t>(row * 9 + col)] != 0 ? white_f_ : black_f_;
  }
  constexpr double kPoint = 1e-7;  // [m] a point sample's half width
  return board_colour(x, y, kPoint, kPoint);
}

Eigen::Vector3f CameraRenderer::board_pixel(int col, int row, double xn, double yn,
                                            float& depth) const noexcept {
  const Eigen::Matrix3d& r = world_rot_cam_;
  const double dx = r(0, 0) * xn + r(0, 1) * yn + r(0, 2);
  const double dy = r(1, 0) * xn + r(1, 1) * yn + r(1, 2);
  const double dz = r(2, 0) * xn + r(2, 1) * yn + r(2, 2);
  if (dz >= -1e-12) {
    depth = std::numeric_limits<float>::infinity();
    return table_f_;
  }
  const double inv_dz = 1.0 / dz;
  const double t = -centre_.z() * inv_dz;
  depth = static_cast<float>(t);
  const double x = centre_.x() + t * dx, y = centre_.y() + t * dy;
  // The pixel's footprint on the plane: dP/du = t / fx (r0 - (r0.z / d.z) d), likewise v.
  const double su = t * inv_fx_, sv = t * inv_fy_;
  const double kx = r(2, 0) * inv_dz, ky = r(2, 1) * inv_dz;
  const double dux = su * (r(0, 0) - kx * dx), duy = su * (r(1, 0) - kx * dy);
  const double dvx = sv * (r(0, 1) - ky * dx), dvy = sv * (r(1, 1) - ky * dy);
  const double hx = 0.5 * (std::abs(dux) + std::abs(dvx)) + 1e-9;
  const double hy = 0.5 * (std::abs(duy) + std::abs(dvy)) + 1e-9;
  for (const Tag& tag : tags_) {
    if (col < tag.x0 || col > tag.x1 || row < tag.y0 || row > tag.y1) continue;
    const double ox = x - tag.centre.x(), oy = y - tag.centre.y();
    const double lx = tag.cos_yaw * ox + tag.sin_yaw * oy;
    const double ly = -tag.sin_yaw * ox + tag.cos_yaw * oy;
    const double reach = std::hypot(hx, hy) * 1.5;  // [m] beyond the footprint, rotated
    if (std::abs(lx) >= tag.paper_half + reach || std::abs(ly) >= tag.paper_half + reach) continue;
    // Inside one cell by more than the footprint: one sample is exact.
    const double cu = lx / tag.cell + 5.5, cv = -ly / tag.cell + 5.5;
    const double margin = reach / tag.cell;
    const double fu = cu - std::floor(cu), fv = cv - std::floor(cv);
    if (std::abs(lx) < tag.paper_half - reach && std::abs(ly) < tag.paper_half - reach &&
        fu > margin && fu < 1 - margin && fv > margin && fv < 1 - margin) {
      return board_point(x, y);
    }
    // On or near a cell edge: supersample the bitmap.
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    for (int j = 0; j < kSub; ++j) {
      for (int i = 0; i < kSub; ++i) {
        const double u = col + (i + 0.5) / kSub - 0.5, v = row + (j + 0.5) / kSub - 0.5;
        const Eigen::Vector2d rs = ray_at(u, v);
        const double sx = r(0, 0) * rs.x() + r(0, 1) * rs.y() + r(0, 2);
        const double sy = r(1, 0) * rs.x() + r(1, 1) * rs.y() + r(1, 2);
        const double sz = r(2, 0) * rs.x() + r(2, 1) * rs.y() + r(2, 2);
        const double ts = -centre_.z() / sz;
        sum += board_point(centre_.x() + ts * sx, centre_.y() + ts * sy);
      }
    }
    return sum / static_cast<float>(kSub * kSub);
  }
  return board_colour(x, y, hx, hy);
}

void CameraRenderer::add_target(const Checkerboard& t) {
  const double s = t.square;
  target_.square = s;
  target_.x_min = -s, target_.x_max = t.inner_cols * s;
  target_.y_min = -s, target_.y_max = t.inner_rows * s;
  // The plate: a box around the squares and their margin, its -z face the print (z = 0).
  const Eigen::Vector3d half((target_.x_max - target_.x_min) / 2 + t.margin,
                             (target_.y_max - target_.y_min) / 2 + t.margin, t.thickness / 2);
  const Eigen::Vector3d centre((target_.x_min + target_.x_max) / 2,
                               (target_.y_min + target_.y_max) / 2, t.thickness / 2);
  target_.board_from_cam = t.world_from_board.linear().transpose() * world_rot_cam_;
  target_.origin = t.world_from_board.inverse() * centre_;
  add_primitive(Kind::kTarget, t.world_from_board * Eigen::Translation3d(centre), half,
                config_.tag_white_bgr);
}

bool CameraRenderer::target_plane(const Eigen::Vector2d& ray, double& x, double& y) const noexcept {
  const Eigen::Vector3d d = target_.board_from_cam * Eigen::Vector3d(ray.x(), ray.y(), 1.0);
  if (std::abs(d.z()) < 1e-12) return false;
  const double t = -target_.origin.z() / d.z();
  if (!(t > 0)) return false;
  x = target_.origin.x() + t * d.x();
  y = target_.origin.y() + t * d.y();
  return true;
}

Eigen::Vector3f CameraRenderer::target_point(double x, double y) const noexcept {
  const Target& t = target_;
  if (x < t.x_min || x >= t.x_max || y < t.y_min || y >= t.y_max) return white_f_;  // margin
  const double inv = 1.0 / t.square;
  // Square (a, b) with a = floor(x / square) + 1 (camera.hpp): black where a + b is even.
  const long a = static_cast<long>(std::floor(x * inv)) + 1;
  const long b = static_cast<long>(std::floor(y * inv)) + 1;
  return (a + b) % 2 == 0 ? black_f_ : white_f_;
}

Eigen::Vector3f CameraRenderer::target_pixel(int col, int row) const noexcept {
  const Target& t = target_;
  double x = 0, y = 0, xu = 0, yu = 0, xv = 0, yv = 0;
  const bool centre_hit = target_plane(ray_at(col, row), x, y);
  // The pixel's footprint on the print from its neighbours' rays (distortion included).
  if (centre_hit && target_plane(ray_at(col + 1, row), xu, yu) &&
      target_plane(ray_at(col, row + 1), xv, yv)) {
    const double hx = 0.5 * (std::abs(xu - x) + std::abs(xv - x));
    const double hy = 0.5 * (std::abs(yu - y) + std::abs(yv - y));
    const double reach = std::hypot(hx, hy) * 1.5;  // [m] beyond the footprint, rotated
    if (x < t.x_min - reach || x > t.x_max + reach || y < t.y_min - reach || y > t.y_max + reach)
      return white_f_;  // in the margin, no square within reach
    // Inside one square by more than the footprint: one sample is exact.
    const double cu = x / t.square, cv = y / t.square;
    const double fu = cu - std::floor(cu), fv = cv - std::floor(cv);
    const double margin = reach / t.square;
    if (fu > margin && fu < 1 - margin && fv > margin && fv < 1 - margin) return target_point(x, y);
  }
  // On or near a square's edge (or a grazing view): supersample the print.
  Eigen::Vector3f sum = Eigen::Vector3f::Zero();
  for (int j = 0; j < kTargetSub; ++j) {
    for (int i = 0; i < kTargetSub; ++i) {
      const double u = col + (i + 0.5) / kTargetSub - 0.5, v = row + (j + 0.5) / kTargetSub - 0.5;
      double sx = 0, sy = 0;
      sum += target_plane(ray_at(u, v), sx, sy) ? target_point(sx, sy) : white_f_;
    }
  }
  return sum / static_cast<float>(kTargetSub * kTargetSub);
}

Eigen::Vector3f CameraRenderer::supersample(int col, int row) const noexcept {
  Eigen::Vector3f sum = Eigen::Vector3f::Zero();
  Hit hit, best;
  for (int j = 0; j < kSub; ++j) {
    for (int i = 0; i < kSub; ++i) {
      const double u = col + (i + 0.5) / kSub - 0.5, v = row + (j + 0.5) / kSub - 0.5;
      const Eigen::Vector2d r = ray_at(u, v);
      const Eigen::Vector3d dir(r.x(), r.y(), 1.0);
      const Eigen::Vector3d d = world_rot_cam_ * dir;
      const double t_board = d.z() < -1e-12 ? -centre_.z() / d.z() : kInf;
      best.t = t_board;
      const Primitive* nearest_prim = nullptr;
      for (const Primitive& p : prims_) {
        if (col < p.x0 || col > p.x1 || row < p.y0 || row > p.y1) continue;
        if (cast(p, dir, hit) && hit.t < best.t) {
          best = hit;
          nearest_prim = &p;
        }
      }
      if (nearest_prim != nullptr && nearest_prim->kind == Kind::kTarget &&
          best.face == kPrintedFace) {
        double x = 0, y = 0;
        const Eigen::Vector3f print = target_plane(r, x, y) ? target_point(x, y) : white_f_;
        sum += print * static_cast<float>(lambert(*nearest_prim, best.normal));
      } else if (nearest_prim != nullptr) {
        sum += shade(*nearest_prim, best.normal);
      } else if (t_board < kInf) {
        sum += board_point(centre_.x() + t_board * d.x(), centre_.y() + t_board * d.y());
      } else {
        sum += table_f_;
      }
    }
  }
  return sum / static_cast<float>(kSub * kSub);
}

void CameraRenderer::render(std::span<const Block> blocks, std::span<const Solid> arm,
                            std::uint64_t frame_index, Frame& out, const Checkerboard* target) {
  if (target != nullptr) validate(*target);
  const int w = config_.intrinsics.width, h = config_.intrinsics.height;
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  out.width = w, out.height = h;
  out.index = frame_index;
  out.timestamp = static_cast<double>(frame_index) / config_.fps;
  if (out.bgr.size() != n * 3) out.bgr.resize(n * 3);
  if (out.depth_mm.size() != n) out.depth_mm.resize(n);
  if (zbuf_.size() != n) {
    zbuf_.resize(n);
    ids_.resize(n);
    shade_.resize(n);
  }

  // Pass 1: the objects into the z-buffer (the board is behind them all: z-tested below).
  std::fill(zbuf_.begin(), zbuf_.end(), std::numeric_limits<float>::infinity());
  std::fill(ids_.begin(), ids_.end(), 0u);
  build_primitives(blocks, arm);
  if (target != nullptr) add_target(*target);  // last: the objects' ids stay as without it
  Hit hit;
  const Eigen::Matrix3d& rwc = world_rot_cam_;
  for (std::size_t pi = 0; pi < prims_.size(); ++pi) {
    const Primitive& p = prims_[pi];
    for (int row = p.y0; row <= p.y1; ++row) {
      for (int col = p.x0; col <= p.x1; ++col) {
        const Eigen::Vector2d r = ray_at(col, row);
        if (!cast(p, Eigen::Vector3d(r.x(), r.y(), 1.0), hit)) continue;
        const std::size_t i = static_cast<std::size_t>(row) * static_cast<std::size_t>(w) +
                              static_cast<std::size_t>(col);
        if (hit.t >= static_cast<double>(zbuf_[i])) continue;
        const double dz = rwc(2, 0) * r.x() + rwc(2, 1) * r.y() + rwc(2, 2);
        if (dz < -1e-12 && hit.t >= -centre_.z() / dz) continue;  // below the board
        zbuf_[i] = static_cast<float>(hit.t);
        ids_[i] = static_cast<std::uint32_t>(pi * 8 + static_cast<std::size_t>(hit.face) + 1);
        const Eigen::Vector3d nw = p.world_from_body * hit.normal;
        const LightingConfig& l = config_.lighting;
        shade_[i] = static_cast<float>(
            (l.ambient + l.directional * std::max(0.0, nw.dot(light_dir_))) * shade_norm_);
      }
    }
  }

  // Pass 2: colour, anti-aliased where the visible surface changes; lighting and noise; the
  // board's depth; then depth noise a row behind.
  const NoiseConfig& nc = config_.noise;
  const bool noisy = nc.enabled;
  const std::uint64_t key = mix64(mix64(nc.seed) ^ (frame_index * 0xD1B54A32D192ED03ULL));
  const std::array<float, 4096>& gauss = gaussian_table();
  const Intrinsics& k = config_.intrinsics;
  const double rmax2 = std::max({k.cx * k.cx, (w - 1 - k.cx) * (w - 1 - k.cx)}) +
                       std::max({k.cy * k.cy, (h - 1 - k.cy) * (h - 1 - k.cy)});
  const float vignette = static_cast<float>(config_.lighting.vignette / rmax2);
  const float sigma_c = static_cast<float>(nc.colour_sigma);

  // Depth of one row, with noise and dropouts; needs the z-buffer of the rows beside it.
  const float threshold = static_cast<float>(nc.edge_threshold);
  const auto edge_p = static_cast<std::uint32_t>(nc.edge_dropout * 65536.0);
  const auto random_p = static_cast<std::uint32_t>(nc.random_dropout * 65536.0);
  const double zmin = config_.depth_min, zmax = config_.depth_max;
  const auto depth_row = [&](int row) {
    for (int col = 0; col < w; ++col) {
      const std::size_t i = static_cast<std::size_t>(row) * static_cast<std::size_t>(w) +
                            static_cast<std::size_t>(col);
      double z = zbuf_[i];
      if (!(z >= zmin && z <= zmax)) {
        out.depth_mm[i] = 0;
        continue;
      }
      if (noisy) {
        // Bits 36..63 of the pixel's hash (colour noise uses 0..35).
        const std::uint64_t bits = mix64(key + i * 0x9E3779B97F4A7C15ULL) >> 36;
        const float zf = zbuf_[i];
        float jump = 0;
        if (col > 0) jump = std::max(jump, std::abs(zf - zbuf_[i - 1]));
        if (col + 1 < w) jump = std::max(jump, std::abs(zf - zbuf_[i + 1]));
        if (row > 0) jump = std::max(jump, std::abs(zf - zbuf_[i - static_cast<std::size_t>(w)]));
        if (row + 1 < h)
          jump = std::max(jump, std::abs(zf - zbuf_[i + static_cast<std::size_t>(w)]));
        const auto u16 = static_cast<std::uint32_t>(bits & 0xFFFFu);
        if (u16 < (jump > threshold ? edge_p : random_p)) {
          out.depth_mm[i] = 0;
          continue;
        }
        z += (nc.depth_sigma_base + nc.depth_sigma_per_m * z) * gauss[(bits >> 16) & 4095u];
      }
      out.depth_mm[i] = static_cast<std::uint16_t>(std::clamp(z * 1000.0 + 0.5, 0.0, 65535.0));
    }
  };

  for (int row = 0; row < h; ++row) {
    const float dv = static_cast<float>(row - k.cy);
    const double yn = (row - k.cy) * inv_fy_;
    for (int col = 0; col < w; ++col) {
      const std::size_t i = static_cast<std::size_t>(row) * static_cast<std::size_t>(w) +
                            static_cast<std::size_t>(col);
      const std::uint32_t id = ids_[i];
      bool edge = false;
      const auto differs = [&](std::size_t j) { return ids_[j] != id && (id | ids_[j]) != 0; };
      if (col > 0 && differs(i - 1)) edge = true;
      if (!edge && col + 1 < w && differs(i + 1)) edge = true;
      if (!edge && row > 0 && differs(i - static_cast<std::size_t>(w))) edge = true;
      if (!edge && row + 1 < h && differs(i + static_cast<std::size_t>(w))) edge = true;
      Eigen::Vector3f c;
      if (id == 0) {  // the board's depth, and its colour unless an object's edge is near
        const Eigen::Vector2d r =
            rays_.empty() ? Eigen::Vector2d((col - k.cx) * inv_fx_, yn) : ray_at(col, row);
        c = board_pixel(col, row, r.x(), r.y(), zbuf_[i]);
        if (edge) c = supersample(col, row);
      } else if (edge) {
        c = supersample(col, row);
      } else {
        const Primitive& p = prims_[(id - 1) / 8];
        if (p.kind == Kind::kTarget && static_cast<int>((id - 1) % 8) == kPrintedFace) {
          c = target_pixel(col, row) * shade_[i];
        } else {
          c = p.paint * shade_[i];
        }
      }
      const float du = static_cast<float>(col - k.cx);
      const float g = 1.0f - vignette * (du * du + dv * dv);
      c = c.cwiseProduct(light_gain_) * g;
      std::uint64_t bits = noisy ? mix64(key + i * 0x9E3779B97F4A7C15ULL) : 0;
      for (int ch = 0; ch < 3; ++ch) {
        float value = c[ch];
        if (noisy) {
          value += sigma_c * gauss[bits & 4095u];
          bits >>= 12;
        }
        out.bgr[i * 3 + static_cast<std::size_t>(ch)] =
            static_cast<std::uint8_t>(std::clamp(value + 0.5f, 0.0f, 255.0f));
      }
    }
    if (row > 0) depth_row(row - 1);  // its neighbours' depths are final now
  }
  depth_row(h - 1);
}

}  // namespace armlab::hil
