// The twin's RGB-D camera renderer: AprilTag and block corners land where the intrinsics and
// pose put them, depth is the true z-distance within the noise model, libapriltag finds the
// board's tags across the lighting range, rendering is deterministic, the arm occludes.
//
// ARMLAB_CAMERA_DUMP=dir writes the rendered frames of these tests as PPM/PGM for a look.
#include "armlab/hil/camera.hpp"

#include <apriltag/apriltag.h>
#include <apriltag/tagStandard41h12.h>
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <utility>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/error.hpp"
#include "armlab/common/kinematics.hpp"
#include "support/blocks.hpp"

namespace armlab::hil {
namespace {

const Board& board() {
  static const Board b = load_board(default_board_path());
  return b;
}

const kin::ArmKinematics& arm() {
  static const kin::ArmKinematics k(load_arm_config(default_config_path()));
  return k;
}

CameraConfig clean_config() {
  CameraConfig c = load_camera_config(default_camera_config_path());
  c.noise.enabled = false;
  return c;
}

void dump(const Frame& f, const std::string& name) {
  const char* dir = std::getenv("ARMLAB_CAMERA_DUMP");
  if (dir == nullptr) return;
  std::ofstream c(std::string(dir) + "/" + name + ".ppm", std::ios::binary);
  c << "P6\n" << f.width << " " << f.height << "\n255\n";
  for (std::size_t i = 0; i < f.bgr.size(); i += 3) {
    c.put(static_cast<char>(f.bgr[i + 2])).put(static_cast<char>(f.bgr[i + 1]));
    c.put(static_cast<char>(f.bgr[i]));
  }
  std::ofstream d(std::string(dir) + "/" + name + "_depth.pgm", std::ios::binary);
  d << "P5\n" << f.width << " " << f.height << "\n65535\n";
  for (const std::uint16_t v : f.depth_mm)
    d.put(static_cast<char>(v >> 8)).put(static_cast<char>(v & 0xFF));
}

using test::cube;

double channel(const Frame& f, int col, int row, int ch) {
  return f.bgr[(static_cast<std::size_t>(row) * static_cast<std::size_t>(f.width) +
                static_cast<std::size_t>(col)) *
                   3 +
               static_cast<std::size_t>(ch)];
}

// Bilinear sample of one colour channel at a sub-pixel position (pixel centres at integers).
double sample(const Frame& f, double u, double v, int ch) {
  const int iu = static_cast<int>(std::floor(u)), iv = static_cast<int>(std::floor(v));
  const double au = u - iu, av = v - iv;
  return (1 - av) * ((1 - au) * channel(f, iu, iv, ch) + au * channel(f, iu + 1, iv, ch)) +
         av * ((1 - au) * channel(f, iu, iv + 1, ch) + au * channel(f, iu + 1, iv + 1, ch));
}

// ---- libapriltag --------------------------------------------------------------------------

struct Detection {
  int id;
  std::array<Eigen::Vector2d, 4> p;  // libapriltag's pixel convention (centres at +0.5)
};

std::vector<Detection> detect(const Frame& f, float decimate) {
  std::vector<std::uint8_t> gray(static_cast<std::size_t>(f.width) *
                                 static_cast<std::size_t>(f.height));
  for (std::size_t i = 0; i < gray.size(); ++i) {
    const double y = 0.114 * f.bgr[i * 3] + 0.587 * f.bgr[i * 3 + 1] + 0.299 * f.bgr[i * 3 + 2];
    gray[i] = static_cast<std::uint8_t>(std::lround(std::min(y, 255.0)));
  }
  image_u8_t im{f.width, f.height, f.width, gray.data()};
  apriltag_family_t* family = tagStandard41h12_create();
  apriltag_detector_t* det = apriltag_detector_create();
  apriltag_detector_add_family(det, family);
  det->quad_decimate = decimate;
  det->nthreads = 1;
  zarray_t* found = apriltag_detector_detect(det, &im);
  std::vector<Detection> out;
  for (int i = 0; i < zarray_size(found); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(found, i, &d);
    Detection o{d->id, {}};
    for (std::size_t k = 0; k < 4; ++k) o.p[k] = {d->p[k][0], d->p[k][1]};
    out.push_back(o);
  }
  apriltag_detections_destroy(found);
  apriltag_detector_destroy(det);
  tagStandard41h12_destroy(family);
  return out;
}

// Checks that every board tag is found once, and returns the largest corner error [px]
// against the projection of its true corners (in libapriltag's convention).
double check_tags(const CameraRenderer& r, const std::vector<Detection>& found,
                  const std::string& what) {
  double worst = 0;
  for (std::size_t t = 0; t < r.board().tags.size(); ++t) {
    const int id = r.board().tags[t].id;
    const auto it =
        std::find_if(found.begin(), found.end(), [&](const Detection& d) { return d.id == id; });
    EXPECT_NE(it, found.end()) << what << ": tag " << id << " not detected (" << found.size()
                               << " detections)";
    if (it == found.end()) continue;
    const auto corners = r.tag_corners(t);
    for (std::size_t k = 0; k < 4; ++k) {
      const Eigen::Vector2d expected = *r.project(corners[k]) + Eigen::Vector2d(0.5, 0.5);
      const double err = (it->p[k] - expected).norm();
      worst = std::max(worst, err);
      EXPECT_LT(err, 0.5) << what << ": tag " << id << " corner " << k << " detected at ("
                          << it->p[k].x() << ", " << it->p[k].y() << "), projected at ("
                          << expected.x() << ", " << expected.y() << ")";
    }
  }
  EXPECT_EQ(found.size(), r.board().tags.size()) << what << ": unexpected extra detections";
  return worst;
}

TEST(CameraConfig, LoadsTheShippedFile) {
  const CameraConfig c = load_camera_config(default_camera_config_path());
  EXPECT_EQ(c.intrinsics.width, 1280);
  EXPECT_EQ(c.intrinsics.height, 720);
  EXPECT_DOUBLE_EQ(c.intrinsics.fx, 904.571);
  EXPECT_DOUBLE_EQ(c.intrinsics.cy, 353.06);
  EXPECT_DOUBLE_EQ(c.fps, 30);
  // About 1 m above the board, looking down, not perfectly aligned.
  const Eigen::Vector3d z = c.world_from_camera.linear().col(2);
  EXPECT_NEAR(c.world_from_camera.translation().z(), 1.0, 0.05);
  const double tilt = std::acos(-z.z());
  EXPECT_GT(tilt, 0.01) << "tilt " << tilt << " rad";
  EXPECT_LT(tilt, 0.15) << "tilt " << tilt << " rad";
  // The image's top looks away from the arm (+y).
  EXPECT_LT(c.world_from_camera.linear().col(1).y(), -0.99);
}

TEST(CameraConfig, ErrorsNameTheFieldAndValue) {
  std::ifstream in(default_camera_config_path());
  std::stringstream s;
  s << in.rdbuf();
  const std::string text = s.str();
  struct Case {
    std::string from, to, field, value;
  };
  const std::vector<Case> cases{
      {"fx: 904.571", "fx: abc", "camera.intrinsics.fx", "'abc'"},
      {"width: 1280 ", "width: 12 ", "camera.width", "12"},
      {"colour_temperature: 5000", "colour_temperature: 1000", "lighting.colour_temperature",
       "1000"},
      {"enabled: true", "enabled: maybe", "noise.enabled", "'maybe'"},
      {"distortion: [0.0, 0.0, 0.0, 0.0, 0.0]", "distortion: [0.1, 0.0]", "camera.distortion",
       "2 numbers"},
      {"table_bgr: [96, 112, 128]", "table_bgr: [96, 300, 128]", "environment.table_bgr", "300"},
      {"look_at: [0.000, 0.150, 0.000]", "look_at: [0.015, 0.210, 1.000]", "camera.pose.look_at",
       "position"},
  };
  for (const Case& c : cases) {
    std::string bad = text;
    const std::size_t at = bad.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    bad.replace(at, c.from.size(), c.to);
    try {
      (void)parse_camera_config(bad, "camera.yaml");
      ADD_FAILURE() << "accepted " << c.to;
    } catch (const ConfigError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("camera.yaml: " + c.field), std::string::npos) << m;
      EXPECT_NE(m.find(c.value), std::string::npos) << m;
    }
  }
}

TEST(Camera, ProjectsTheOpticalAxisToThePrincipalPoint) {
  const CameraRenderer r(clean_config(), board());
  const Eigen::Isometry3d& wc = r.config().world_from_camera;
  const Eigen::Vector2d p = *r.project(wc * Eigen::Vector3d(0, 0, 1.0));
  EXPECT_NEAR(p.x(), 635.981, 1e-9);
  EXPECT_NEAR(p.y(), 353.06, 1e-9);
  const Eigen::Vector2d q = *r.project(wc * Eigen::Vector3d(0.1, -0.05, 1.0));
  EXPECT_NEAR(q.x(), 635.981 + 90.4571, 1e-9);
  EXPECT_NEAR(q.y(), 353.06 - 45.26475, 1e-9);
  EXPECT_FALSE(r.project(wc * Eigen::Vector3d(0, 0, -1.0)).has_value());
}

// Given a clean frame of the bare board, when libapriltag (full resolution) looks at it,
// then it finds the board's four tags with their corners within 0.5 px of the projection.
TEST(Camera, AprilTagCornersLandOnTheirProjection) {
  CameraRenderer r(clean_config(), board());
  Frame f;
  r.render({}, {}, 0, f);
  dump(f, "board_clean");
  const double worst = check_tags(r, detect(f, 1.0f), "clean, decimate 1");
  std::cout << "worst tag corner error " << worst << " px\n";
}

// Tags turned on the board: the bitmap turns with the yaw, corners still on the projection.
TEST(Camera, AprilTagCornersOfYawedTags) {
  Board b = board();
  const std::array<double, 4> yaw{0.4, -1.2, 2.5, kPi};
  for (std::size_t i = 0; i < b.tags.size() && i < 4; ++i) b.tags[i].yaw = yaw[i];
  CameraRenderer r(clean_config(), b);
  Frame f;
  r.render({}, {}, 0, f);
  dump(f, "board_yawed");
  const double worst = check_tags(r, detect(f, 1.0f), "yawed tags");
  std::cout << "worst corner error of yawed tags " << worst << " px\n";
}

// The same with lens distortion configured: rays and project() agree.
TEST(Camera, AprilTagCornersWithDistortion) {
  CameraConfig c = clean_config();
  c.intrinsics.distortion = {0.08, -0.15, 0.001, -0.0005, 0.05};
  CameraRenderer r(c, board());
  Frame f;
  r.render({}, {}, 0, f);
  dump(f, "board_distorted");
  const double worst = check_tags(r, detect(f, 1.0f), "distorted");
  std::cout << "worst tag corner error with distortion " << worst << " px\n";
}

// Given noise on, when the light spans brightness 0.6..1.4 and 3000..6500 K, then the
// default detector (decimate 2) still finds all four tags.
TEST(Camera, AprilTagsAreFoundAcrossTheLightingRange) {
  CameraRenderer r(load_camera_config(default_camera_config_path()), board());
  ASSERT_TRUE(r.config().noise.enabled);
  const std::vector<Block> blocks{cube(1, Colour::kRed, kLargeBlock, 0.1, 0.2, 0.3),
                                  cube(2, Colour::kBlue, kSmallBlock, -0.15, 0.1, 0.8)};
  const std::vector<Solid> solids = arm_solids(arm(), {0.0, -1.80, 1.55, 0.8, 0.0}, 0.03);
  Frame f;
  std::uint64_t k = 0;
  // The range's corners and its centre.
  const std::vector<std::pair<double, double>> lights{
      {0.6, 3000.0}, {0.6, 6500.0}, {1.0, 5000.0}, {1.4, 3000.0}, {1.4, 6500.0}};
  for (const auto& [brightness, kelvin] : lights) {
    LightingConfig l = r.config().lighting;
    l.brightness = brightness;
    l.colour_temperature = kelvin;
    r.set_lighting(l);
    r.render(blocks, solids, k++, f);
    std::ostringstream what;
    what << "brightness " << brightness << ", " << kelvin << " K";
    const auto found = detect(f, 2.0f);
    for (const BoardTag& t : board().tags) {
      EXPECT_TRUE(
          std::any_of(found.begin(), found.end(), [&](const Detection& d) { return d.id == t.id; }))
          << what.str() << ": tag " << t.id << " not found";
    }
    if (brightness == 0.6 && kelvin == 3000.0) dump(f, "lighting_dim_warm");
    if (brightness == 1.4 && kelvin == 6500.0) dump(f, "lighting_bright_cool");
  }
}

TEST(Camera, WarmLightBoostsRedAndCoolBoostsBlue) {
  CameraRenderer r(clean_config(), board());
  const std::vector<Block> blocks{cube(1, Colour::kYellow, kLargeBlock, 0.02, 0.22, 0.0)};
  const Eigen::Vector2d c = *r.project({0.02, 0.22, kLargeBlock});
  const int col = static_cast<int>(std::lround(c.x())), row = static_cast<int>(std::lround(c.y()));
  Frame f;
  std::array<std::array<double, 3>, 3> bgr{};
  const std::array<double, 3> kelvin{3000, 5000, 6500};
  for (std::size_t i = 0; i < 3; ++i) {
    LightingConfig l = r.config().lighting;
    l.colour_temperature = kelvin[i];
    r.set_lighting(l);
    r.render(blocks, {}, 0, f);
    for (int ch = 0; ch < 3; ++ch) bgr[i][static_cast<std::size_t>(ch)] = channel(f, col, row, ch);
  }
  EXPECT_GT(bgr[0][2] / bgr[0][1], bgr[1][2] / bgr[1][1] * 1.05) << "R/G at 3000 K vs 5000 K";
  EXPECT_GT(bgr[2][0] / bgr[2][1], bgr[1][0] / bgr[1][1] * 1.05) << "B/G at 6500 K vs 5000 K";
}

// Top face corners: find the top face's four edges in the image (the 50 % crossing of the
// colour between face and board along each edge's normal), fit lines, intersect them, and
// compare with the projected corners.
TEST(Camera, CubeTopFaceCornersLandOnTheirProjection) {
  CameraRenderer r(clean_config(), board());
  for (const double yaw : {0.35, -0.6}) {
    // Below the camera centre, so no side face shows: the top face borders the board.
    const Block b = cube(1, Colour::kYellow, kSmallBlock, 0.02, 0.22, yaw);
    Frame f;
    r.render(std::vector<Block>{b}, {}, 0, f);
    dump(f, "cube_top");
    const double h = b.size / 2;
    std::array<Eigen::Vector2d, 4> corner;
    const std::array<Eigen::Vector2d, 4> local{Eigen::Vector2d(-h, -h), Eigen::Vector2d(h, -h),
                                               Eigen::Vector2d(h, h), Eigen::Vector2d(-h, h)};
    Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
    for (std::size_t i = 0; i < 4; ++i) {
      corner[i] = *r.project(b.pose * Eigen::Vector3d(local[i].x(), local[i].y(), h));
      centroid += corner[i] / 4;
    }
    constexpr int kRed = 2;  // the channel with the most contrast between yellow and the mat
    std::array<Eigen::Vector3d, 4> lines;  // a x + b y = c, (a, b) unit
    for (std::size_t e = 0; e < 4; ++e) {
      const Eigen::Vector2d a = corner[e], bb = corner[(e + 1) % 4];
      const Eigen::Vector2d dir = (bb - a).normalized();
      Eigen::Vector2d normal(-dir.y(), dir.x());
      if (normal.dot(0.5 * (a + bb) - centroid) < 0) normal = -normal;  // outward
      std::vector<Eigen::Vector2d> pts;
      for (double s = 0.2; s <= 0.8; s += 0.02) {
        const Eigen::Vector2d p0 = a + s * (bb - a);
        const double inside = sample(f, p0.x() - 4 * normal.x(), p0.y() - 4 * normal.y(), kRed);
        const double outside = sample(f, p0.x() + 4 * normal.x(), p0.y() + 4 * normal.y(), kRed);
        const double mid = 0.5 * (inside + outside);
        double prev = inside;
        for (double t = -4 + 0.02; t <= 4; t += 0.02) {
          const Eigen::Vector2d p = p0 + t * normal;
          const double v = sample(f, p.x(), p.y(), kRed);
          if ((prev - mid) * (v - mid) <= 0 && prev != v) {
            const double tc = t - 0.02 * (v - mid) / (v - prev);
            pts.push_back(p0 + tc * normal);
            break;
          }
          prev = v;
        }
      }
      ASSERT_GT(pts.size(), 20u) << "edge " << e << ": too few crossings";
      Eigen::Vector2d m = Eigen::Vector2d::Zero();
      for (const auto& p : pts) m += p / static_cast<double>(pts.size());
      Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
      for (const auto& p : pts) cov += (p - m) * (p - m).transpose();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
      const Eigen::Vector2d n = eig.eigenvectors().col(0);  // smallest eigenvalue: the normal
      lines[e] = {n.x(), n.y(), n.dot(m)};
    }
    for (std::size_t i = 0; i < 4; ++i) {
      // Corner i lies on edges i-1 and i.
      const Eigen::Vector3d& l0 = lines[(i + 3) % 4];
      const Eigen::Vector3d& l1 = lines[i];
      Eigen::Matrix2d a;
      a << l0.x(), l0.y(), l1.x(), l1.y();
      const Eigen::Vector2d found = a.inverse() * Eigen::Vector2d(l0.z(), l1.z());
      const double err = (found - corner[i]).norm();
      EXPECT_LT(err, 0.5) << "yaw " << yaw << " corner " << i << ": image (" << found.x() << ", "
                          << found.y() << "), projected (" << corner[i].x() << ", " << corner[i].y()
                          << "), error " << err << " px";
    }
  }
}

// Depth over a cube's top face, against the z-depth of the face's plane along each pixel's ray.
struct DepthStats {
  int pixels = 0, dropouts = 0;
  double median = 0, sigma = 0, max_abs = 0;  // [mm] measured - true
};

DepthStats top_face_depth(const CameraRenderer& r, const Frame& f, const Block& b) {
  const Eigen::Isometry3d cw = r.camera_from_world();
  const Eigen::Vector3d n_c = cw.linear() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d p_c = cw * (b.pose * Eigen::Vector3d(0, 0, b.size / 2));
  const Eigen::Isometry3d body_from_world = b.pose.inverse();
  const auto& k = r.config().intrinsics;
  std::vector<double> diff;
  DepthStats s;
  for (int row = 0; row < f.height; ++row) {
    for (int col = 0; col < f.width; ++col) {
      const Eigen::Vector3d ray((col - k.cx) / k.fx, (row - k.cy) / k.fy, 1.0);
      const double z = n_c.dot(p_c) / n_c.dot(ray);  // the top plane's z-depth on this ray
      const Eigen::Vector3d on_face = body_from_world * (r.config().world_from_camera * (z * ray));
      // Inside the face by 2 mm, clear of the edges' dropouts.
      if (std::abs(on_face.x()) > b.size / 2 - 0.002 || std::abs(on_face.y()) > b.size / 2 - 0.002)
        continue;
      ++s.pixels;
      const std::uint16_t d =
          f.depth_mm[static_cast<std::size_t>(row) * static_cast<std::size_t>(f.width) +
                     static_cast<std::size_t>(col)];
      if (d == 0) {
        ++s.dropouts;
        continue;
      }
      diff.push_back(d - z * 1000);
    }
  }
  if (diff.empty()) return s;
  std::sort(diff.begin(), diff.end());
  s.median = diff[diff.size() / 2];
  double sum = 0, sum_sq = 0;
  for (const double d : diff) {
    sum += d, sum_sq += d * d;
    s.max_abs = std::max(s.max_abs, std::abs(d));
  }
  const double mean = sum / static_cast<double>(diff.size());
  s.sigma = std::sqrt(sum_sq / static_cast<double>(diff.size()) - mean * mean);
  return s;
}

TEST(Camera, DepthAtABlockTopIsTheTrueZDistance) {
  const std::vector<Block> blocks{cube(1, Colour::kGreen, kLargeBlock, 0.12, 0.30, 0.4),
                                  cube(2, Colour::kViolet, kSmallBlock, -0.2, 0.05, 1.1,
                                       kLargeBlock)};  // on top of something 38 mm high
  {
    CameraRenderer r(clean_config(), board());
    Frame f;
    r.render(blocks, {}, 0, f);
    for (const Block& b : blocks) {
      const DepthStats s = top_face_depth(r, f, b);
      ASSERT_GT(s.pixels, 300) << "block " << b.id;
      EXPECT_EQ(s.dropouts, 0) << "block " << b.id;
      EXPECT_LE(s.max_abs, 0.5 + 1e-3) << "block " << b.id << ": depth off by " << s.max_abs
                                       << " mm (only rounding to mm allowed)";
      EXPECT_LT(std::abs(s.median), 1.0) << "block " << b.id << ": median " << s.median << " mm";
    }
  }
  {
    CameraRenderer r(load_camera_config(default_camera_config_path()), board());
    const NoiseConfig& n = r.config().noise;
    Frame f;
    r.render(blocks, {}, 7, f);
    dump(f, "blocks_noisy");
    for (const Block& b : blocks) {
      const DepthStats s = top_face_depth(r, f, b);
      const double z = (r.camera_from_world() * b.pose.translation()).z();
      const double sigma = 1000 * (n.depth_sigma_base + n.depth_sigma_per_m * z);  // [mm]
      EXPECT_LT(std::abs(s.median), 3 * sigma)
          << "block " << b.id << ": median " << s.median << " mm, sigma " << sigma << " mm";
      // The spread is the model's (rounding to mm adds 1/12 mm^2).
      const double expected = std::sqrt(sigma * sigma + 1.0 / 12);
      EXPECT_NEAR(s.sigma, expected, 0.25 * expected) << "block " << b.id;
      EXPECT_LT(s.dropouts, std::max(3, s.pixels / 50)) << "block " << b.id << " of " << s.pixels;
    }
  }
}

// Dropouts concentrate at depth edges: a block's outline loses about edge_dropout of its
// pixels, the flat board about random_dropout.
TEST(Camera, DepthDropsOutAtEdges) {
  CameraRenderer r(load_camera_config(default_camera_config_path()), board());
  const NoiseConfig& n = r.config().noise;
  const std::vector<Block> blocks{cube(1, Colour::kOrange, kLargeBlock, 0.1, 0.25, 0.2)};
  Frame clean, noisy;
  r.set_noise([&] {
    NoiseConfig c = n;
    c.enabled = false;
    return c;
  }());
  r.render(blocks, {}, 3, clean);
  r.set_noise(load_camera_config(default_camera_config_path()).noise);
  r.render(blocks, {}, 3, noisy);
  int edge = 0, edge_zero = 0, flat = 0, flat_zero = 0;
  const int w = clean.width;
  for (int row = 1; row + 1 < clean.height; ++row) {
    for (int col = 1; col + 1 < w; ++col) {
      const std::size_t i = static_cast<std::size_t>(row * w + col);
      int jump = 0;
      for (const std::size_t j :
           {i - 1, i + 1, i - static_cast<std::size_t>(w), i + static_cast<std::size_t>(w)})
        jump = std::max(jump, std::abs(clean.depth_mm[i] - clean.depth_mm[j]));
      const bool zero = noisy.depth_mm[i] == 0;
      if (jump > 10) {
        ++edge, edge_zero += zero;
      } else if (jump <= 2) {
        ++flat, flat_zero += zero;
      }
    }
  }
  ASSERT_GT(edge, 100);
  const double edge_rate = static_cast<double>(edge_zero) / edge;
  const double flat_rate = static_cast<double>(flat_zero) / flat;
  EXPECT_NEAR(edge_rate, n.edge_dropout, 0.1) << edge_zero << " of " << edge << " edge pixels";
  EXPECT_NEAR(flat_rate, n.random_dropout, 0.001) << flat_zero << " of " << flat;
}

TEST(Camera, RenderingIsDeterministicForASeed) {
  const std::vector<Block> blocks{cube(1, Colour::kRed, kLargeBlock, 0.1, 0.2, 0.3)};
  const std::vector<Solid> solids = arm_solids(arm(), {0.2, -0.5, 0.3, 0.9, 0.1}, 0.025);
  CameraConfig c = load_camera_config(default_camera_config_path());
  CameraRenderer a(c, board()), b(c, board());
  c.noise.seed = 2;
  CameraRenderer other(c, board());
  Frame fa, fb, fo, fk;
  a.render(blocks, solids, 5, fa);
  b.render(blocks, solids, 5, fb);
  other.render(blocks, solids, 5, fo);
  a.render(blocks, solids, 6, fk);
  EXPECT_EQ(fa.bgr, fb.bgr);
  EXPECT_EQ(fa.depth_mm, fb.depth_mm);
  EXPECT_NE(fa.bgr, fo.bgr);
  EXPECT_NE(fa.depth_mm, fo.depth_mm);
  EXPECT_NE(fa.bgr, fk.bgr) << "frames 5 and 6 have the same noise";
  // Rendering into a used frame gives the same bytes as into a fresh one.
  a.render(blocks, solids, 5, fk);
  EXPECT_EQ(fa.bgr, fk.bgr);
  EXPECT_EQ(fa.depth_mm, fk.depth_mm);
  EXPECT_DOUBLE_EQ(fa.timestamp, 5.0 / 30.0);
}

// Colour noise has the configured spread on the flat mat.
TEST(Camera, ColourNoiseHasTheConfiguredSigma) {
  const CameraConfig noisy_config = load_camera_config(default_camera_config_path());
  CameraRenderer noisy(noisy_config, board()), clean(clean_config(), board());
  Frame fn, fc;
  noisy.render({}, {}, 1, fn);
  clean.render({}, {}, 1, fc);
  double sum = 0, sum_sq = 0;
  int n = 0;
  for (int row = 200; row < 260; ++row) {
    for (int col = 300; col < 400; ++col) {
      const double d = channel(fn, col, row, 1) - channel(fc, col, row, 1);
      sum += d, sum_sq += d * d, ++n;
    }
  }
  const double sigma = std::sqrt(sum_sq / n - (sum / n) * (sum / n));
  EXPECT_NEAR(sigma, noisy_config.noise.colour_sigma, 0.3) << "mean " << sum / n;
  EXPECT_NEAR(sum / n, 0.0, 0.2);
}

// A block under the gripper: where the arm covers it, the camera sees the arm (colour and
// nearer depth), and the block's visible area shrinks.
TEST(Camera, TheArmOccludesABlockUnderTheGripper) {
  CameraRenderer r(clean_config(), board());
  const kin::JointAngles q{0.0, 0.0, 0.0, kPi / 2, 0.0};  // the gripper points down
  const Eigen::Isometry3d tool = arm().fk_world(q);
  ASSERT_NEAR(tool.translation().z(), 0.30457 - 0.158575, 1e-6);
  const Block b =
      cube(1, Colour::kYellow, kSmallBlock, tool.translation().x(), tool.translation().y(), 0.0);
  const std::vector<Block> blocks{b};
  const std::vector<Solid> solids = arm_solids(arm(), q, 0.02);
  Frame without, with;
  r.render(blocks, {}, 0, without);
  r.render(blocks, solids, 0, with);
  dump(with, "arm_occludes");
  const auto yellow = [](const Frame& f, std::size_t i) {
    return f.bgr[i * 3 + 2] > 150 && f.bgr[i * 3 + 1] > 140 && f.bgr[i * 3] < 90;
  };
  int seen_without = 0, seen_with = 0;
  for (std::size_t i = 0; i < without.depth_mm.size(); ++i) {
    seen_without += yellow(without, i);
    seen_with += yellow(with, i);
  }
  EXPECT_GT(seen_without, 300);
  EXPECT_LT(seen_with, seen_without / 10)
      << "yellow pixels: " << seen_with << " with the arm, " << seen_without << " without";
  const Eigen::Vector2d c = *r.project(b.pose * Eigen::Vector3d(0, 0, b.size / 2));
  const std::size_t i = static_cast<std::size_t>(std::lround(c.y())) * 1280 +
                        static_cast<std::size_t>(std::lround(c.x()));
  const double block_depth =
      (r.camera_from_world() * (b.pose * Eigen::Vector3d(0, 0, b.size / 2))).z();
  EXPECT_NEAR(without.depth_mm[i], block_depth * 1000, 1.0);
  EXPECT_LT(with.depth_mm[i], (block_depth - 0.1) * 1000) << "the arm is above the block";
  EXPECT_GT(with.depth_mm[i], 600);
  // Elsewhere the two frames agree (the arm changes only what it covers).
  const std::size_t far = 100 * 1280 + 100;
  EXPECT_EQ(with.depth_mm[far], without.depth_mm[far]);
}

// Blocks occlude each other and the board: a block on a block shows its own top depth.
TEST(Camera, StackedAndNeighbouringShapesOcclude) {
  CameraRenderer r(clean_config(), board());
  std::vector<Block> blocks{cube(1, Colour::kRed, kLargeBlock, -0.1, 0.3, 0.0),
                            cube(2, Colour::kBlue, kSmallBlock, -0.1, 0.3, 0.5, kLargeBlock)};
  for (const Shape shape : {Shape::kCylinder, Shape::kSemicircle, Shape::kArch}) {
    Block d = cube(3 + static_cast<int>(shape), Colour::kGreen, kLargeBlock,
                   -0.3 + 0.1 * static_cast<int>(shape), 0.05, 0.3);
    d.shape = shape;
    d.pose.translation().z() = d.height() / 2;
    blocks.push_back(d);
  }
  Frame f;
  r.render(blocks, {}, 0, f);
  dump(f, "shapes");
  for (const Block& b : blocks) {
    const Eigen::Vector3d top = b.pose * Eigen::Vector3d(0, 0, b.height() / 2);
    const Eigen::Vector2d c = *r.project(top);
    const std::size_t i = static_cast<std::size_t>(std::lround(c.y())) * 1280 +
                          static_cast<std::size_t>(std::lround(c.x()));
    if (b.id == 1) {
      // Covered by block 2: the camera sees the small blue cube's top, 25 mm nearer.
      const double z2 =
          (r.camera_from_world() * (blocks[1].pose * Eigen::Vector3d(0, 0, kSmallBlock / 2))).z();
      EXPECT_NEAR(f.depth_mm[i], z2 * 1000, 1.0) << "block 1 under block 2";
      EXPECT_GT(f.bgr[i * 3], 150) << "blue on top";
      continue;
    }
    // Every other top centre is visible (an arch's top is solid above its tunnel).
    const double z = (r.camera_from_world() * top).z();
    EXPECT_NEAR(f.depth_mm[i], z * 1000, 1.0) << to_string(b.shape) << " block " << b.id;
    const auto paint = paint_bgr(b.colour);
    // Top faces show their paint (light gain 1 at 5000 K, the vignette a few per cent).
    EXPECT_NEAR(f.bgr[i * 3 + 2], paint[2], 0.06 * paint[2] + 2) << "block " << b.id;
    EXPECT_NEAR(f.bgr[i * 3 + 1], paint[1], 0.06 * paint[1] + 2) << "block " << b.id;
  }
}

}  // namespace
}  // namespace armlab::hil
