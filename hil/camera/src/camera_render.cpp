// The twin's RGB-D camera renderer: construction (tag bitmaps, ray tables, lighting), the
// frame's two passes and its lighting and noise. The objects' ray casting is in
// camera_objects.cpp, the board's colour in camera_board.cpp, the checkerboard's print in
// camera_target.cpp. See camera.hpp for the conventions and the model.
#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <apriltag/tagStandard41h12.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "armlab/common/error.hpp"
#include "armlab/hil/camera.hpp"
#include "camera_detail.hpp"
#include "camera_noise.hpp"

namespace armlab::hil {

using detail::kInf;
using detail::to_float;

namespace {

constexpr double kReferenceTemperature = 5000.0;  // [K] the camera's white balance

// Relative spectral radiance of a black body at temperature t [K], wavelength l [m].
double planck(double l, double t) {
  constexpr double kC2 = 1.438776877e-2;  // [m K] second radiation constant hc/k
  return 1.0 / (std::pow(l, 5) * (std::exp(kC2 / (l * t)) - 1.0));
}

// static_cast<std::uint8_t>(std::clamp(x, 0.0f, 255.0f)) for |x| < 2^31, without branches:
// truncation and the clamp commute on integers.
inline std::uint8_t to_u8(float x) noexcept {
  return static_cast<std::uint8_t>(std::clamp(static_cast<int>(x), 0, 255));
}
// The same to 0..65535 for a double.
inline std::uint16_t to_u16(double x) noexcept {
  return static_cast<std::uint16_t>(std::clamp(static_cast<long>(x), 0L, 65535L));
}

}  // namespace

struct CameraRenderer::FrameNoise {
  bool noisy = false;
  std::uint64_t key = 0;  // frame_key(seed, frame index)
  const std::array<float, 4096>* gauss = nullptr;
  float vignette = 0;   // [1/px^2] relative darkening per squared pixel distance from (cx, cy)
  float sigma_c = 0;    // [DN]
  float threshold = 0;  // [m] depth edge
  std::uint32_t edge_p = 0, random_p = 0;  // dropout probabilities in 1/65536
  double zmin = 0, zmax = 0;               // [m]
  double sigma_base = 0, sigma_per_m = 0;  // [m], [m/m]
};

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
  build_ray_tables();
  load_tags();
}

void CameraRenderer::build_ray_tables() {
  const int w = config_.intrinsics.width, h = config_.intrinsics.height;
  const Intrinsics& k = config_.intrinsics;
  for (int col = 0; col < w; ++col) {
    col_x_.push_back((col - k.cx) * inv_fx_);
    const float du = static_cast<float>(col - k.cx);
    col_du2_.push_back(du * du);
  }
  for (int row = 0; row < h; ++row) row_y_.push_back((row - k.cy) * inv_fy_);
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
}

void CameraRenderer::load_tags() {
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

void CameraRenderer::begin_frame(Frame& out) {
  const int w = config_.intrinsics.width, h = config_.intrinsics.height;
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  out.width = w, out.height = h;
  if (out.bgr.size() != n * 3) out.bgr.resize(n * 3);
  if (out.depth_mm.size() != n) out.depth_mm.resize(n);
  if (board_view_.empty()) build_board_view();
  if (zbuf_.size() != n) {
    zbuf_.assign(n, std::numeric_limits<float>::infinity());
    ids_.assign(n, 0u);
    shade_.resize(n);
    depth_.resize(n);
    noise_bits_.resize(2 * static_cast<std::size_t>(w));
    prims_.clear();
  }
  // Pass 1 wrote only inside the last frame's rectangles: clear those, not the frame.
  for (const Primitive& p : prims_) {
    for (int row = p.y0; row <= p.y1; ++row) {
      const std::size_t i0 = static_cast<std::size_t>(row) * static_cast<std::size_t>(w) +
                             static_cast<std::size_t>(p.x0);
      const std::size_t len = static_cast<std::size_t>(p.x1 - p.x0 + 1);
      std::fill_n(zbuf_.begin() + static_cast<std::ptrdiff_t>(i0), len,
                  std::numeric_limits<float>::infinity());
      std::fill_n(ids_.begin() + static_cast<std::ptrdiff_t>(i0), len, 0u);
    }
  }
  prims_.clear();
}

void CameraRenderer::render(std::span<const Block> blocks, std::span<const Solid> arm,
                            std::uint64_t frame_index, Frame& out, const Checkerboard* target) {
  if (target != nullptr) validate(*target);
  begin_frame(out);
  out.index = frame_index;
  out.timestamp = static_cast<double>(frame_index) / config_.fps;

  // Pass 1: the objects into the z-buffer (the board is behind them all: z-tested there).
  build_primitives(blocks, arm);
  if (target != nullptr) add_target(*target);  // last: the objects' ids stay as without it
  for (std::size_t pi = 0; pi < prims_.size(); ++pi) rasterise(pi);
  candidates_.resize(prims_.size());

  // Pass 2: colour, lighting and noise row by row; depth noise a row behind, once the
  // depths of the rows beside it are final.
  const NoiseConfig& nc = config_.noise;
  const Intrinsics& k = config_.intrinsics;
  const int w = k.width, h = k.height;
  FrameNoise fn;
  fn.noisy = nc.enabled;
  fn.key = frame_key(nc.seed, frame_index);
  fn.gauss = &gaussian_table();
  const double rmax2 = std::max({k.cx * k.cx, (w - 1 - k.cx) * (w - 1 - k.cx)}) +
                       std::max({k.cy * k.cy, (h - 1 - k.cy) * (h - 1 - k.cy)});
  fn.vignette = static_cast<float>(config_.lighting.vignette / rmax2);
  fn.sigma_c = static_cast<float>(nc.colour_sigma);
  fn.threshold = static_cast<float>(nc.edge_threshold);
  fn.edge_p = static_cast<std::uint32_t>(nc.edge_dropout * 65536.0);
  fn.random_p = static_cast<std::uint32_t>(nc.random_dropout * 65536.0);
  fn.zmin = config_.depth_min, fn.zmax = config_.depth_max;
  fn.sigma_base = nc.depth_sigma_base, fn.sigma_per_m = nc.depth_sigma_per_m;
  for (int row = 0; row < h; ++row) {
    colour_row(row, fn, out);
    if (row > 0) depth_row(row - 1, fn, out);
  }
  depth_row(h - 1, fn, out);
}

void CameraRenderer::colour_row(int row, const FrameNoise& fn, Frame& out) {
  const int w = config_.intrinsics.width, h = config_.intrinsics.height;
  const std::size_t stride = static_cast<std::size_t>(w);
  const std::size_t row0 = static_cast<std::size_t>(row) * stride;
  const float dv = static_cast<float>(row - config_.intrinsics.cy);
  const float dv2 = dv * dv;
  std::uint64_t* bits_row = noise_bits_.data() + static_cast<std::size_t>(row % 2) * stride;
  const std::array<float, 4096>& gauss = *fn.gauss;
  for (int col = 0; col < w; ++col) {
    const std::size_t i = row0 + static_cast<std::size_t>(col);
    const std::uint32_t id = ids_[i];
    const auto differs = [&](std::size_t j) { return ids_[j] != id && (id | ids_[j]) != 0; };
    const bool edge = (col > 0 && differs(i - 1)) || (col + 1 < w && differs(i + 1)) ||
                      (row > 0 && differs(i - stride)) || (row + 1 < h && differs(i + stride));
    Eigen::Vector3f c;
    if (edge) {
      c = supersample(col, row);
    } else if (id == 0) {
      c = board_view_[i];
    } else {
      const Primitive& p = prims_[(id - 1) / 8];
      if (p.kind == Kind::kTarget && static_cast<int>((id - 1) % 8) == kPrintedFace) {
        c = target_pixel(col, row) * shade_[i];
      } else {
        c = p.paint * shade_[i];
      }
    }
    depth_[i] = id == 0 ? board_depth_[i] : zbuf_[i];
    const float g = 1.0f - fn.vignette * (col_du2_[static_cast<std::size_t>(col)] + dv2);
    std::uint64_t bits = 0;
    if (fn.noisy) {
      bits = pixel_bits(fn.key, i);
      bits_row[col] = bits;
    }
    std::uint8_t* px = out.bgr.data() + i * 3;
    for (int ch = 0; ch < 3; ++ch) {
      float value = c[ch] * light_gain_[ch] * g;
      if (fn.noisy) {
        value += fn.sigma_c * gauss[bits & 4095u];
        bits >>= 12;
      }
      px[ch] = to_u8(value + 0.5f);
    }
  }
}

void CameraRenderer::depth_row(int row, const FrameNoise& fn, Frame& out) const {
  const int w = config_.intrinsics.width, h = config_.intrinsics.height;
  const std::size_t stride = static_cast<std::size_t>(w);
  const std::size_t row0 = static_cast<std::size_t>(row) * stride;
  const std::uint64_t* bits_row = noise_bits_.data() + static_cast<std::size_t>(row % 2) * stride;
  const std::array<float, 4096>& gauss = *fn.gauss;
  for (int col = 0; col < w; ++col) {
    const std::size_t i = row0 + static_cast<std::size_t>(col);
    double z = depth_[i];
    if (!(z >= fn.zmin && z <= fn.zmax)) {
      out.depth_mm[i] = 0;
      continue;
    }
    if (fn.noisy) {
      // Bits 36..63 of the pixel's hash (colour noise uses 0..35).
      const std::uint64_t bits = bits_row[col] >> 36;
      const float zf = depth_[i];
      float jump = 0;
      if (col > 0) jump = std::max(jump, std::abs(zf - depth_[i - 1]));
      if (col + 1 < w) jump = std::max(jump, std::abs(zf - depth_[i + 1]));
      if (row > 0) jump = std::max(jump, std::abs(zf - depth_[i - stride]));
      if (row + 1 < h) jump = std::max(jump, std::abs(zf - depth_[i + stride]));
      const auto u16 = static_cast<std::uint32_t>(bits & 0xFFFFu);
      if (u16 < (jump > fn.threshold ? fn.edge_p : fn.random_p)) {
        out.depth_mm[i] = 0;
        continue;
      }
      z += (fn.sigma_base + fn.sigma_per_m * z) * gauss[(bits >> 16) & 4095u];
    }
    out.depth_mm[i] = to_u16(z * 1000.0 + 0.5);
  }
}

}  // namespace armlab::hil
