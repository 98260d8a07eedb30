// The camera renderer's objects: the blocks, the arm's solids and the checkerboard's plate
// as primitives, ray-cast analytically into the z-buffer (pass 1) and supersampled where the
// visible surface changes.
#include <algorithm>
#include <cmath>

#include "armlab/hil/camera.hpp"
#include "camera_detail.hpp"

namespace armlab::hil {

using detail::clip_cylinder;
using detail::clip_slab;
using detail::cylinder_interval;
using detail::cylinder_normal;
using detail::Interval;
using detail::kInf;
using detail::kMinT;
using detail::kSub;

namespace {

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

}  // namespace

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
  p.paint = detail::to_float(bgr);
  for (std::size_t f = 0; f < 6; ++f) {  // lambert() of the flat faces' normals
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    normal[static_cast<Eigen::Index>(f / 2)] = f % 2 == 0 ? -1.0 : 1.0;
    p.face_shade[f] = static_cast<float>(lambert(p, normal));
  }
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

// flatten: the ray cast and its Eigen products inline in the loops over pixels and samples.
[[gnu::flatten]] void CameraRenderer::rasterise(std::size_t index) {
  const Primitive& p = prims_[index];
  const std::size_t w = static_cast<std::size_t>(config_.intrinsics.width);
  const Eigen::Matrix3d& rwc = world_rot_cam_;
  const LightingConfig& l = config_.lighting;
  Hit hit;
  for (int row = p.y0; row <= p.y1; ++row) {
    for (int col = p.x0; col <= p.x1; ++col) {
      const Eigen::Vector2d r = pixel_ray(col, row);
      if (!cast(p, Eigen::Vector3d(r.x(), r.y(), 1.0), hit)) continue;
      const std::size_t i = static_cast<std::size_t>(row) * w + static_cast<std::size_t>(col);
      if (hit.t >= static_cast<double>(zbuf_[i])) continue;
      const double dz = rwc(2, 0) * r.x() + rwc(2, 1) * r.y() + rwc(2, 2);
      if (dz < -1e-12 && hit.t >= -centre_.z() / dz) continue;  // below the board
      zbuf_[i] = static_cast<float>(hit.t);
      ids_[i] = static_cast<std::uint32_t>(index * 8 + static_cast<std::size_t>(hit.face) + 1);
      if (hit.face < 6) {
        shade_[i] = p.face_shade[static_cast<std::size_t>(hit.face)];
      } else {
        const Eigen::Vector3d nw = p.world_from_body * hit.normal;
        shade_[i] = static_cast<float>(
            (l.ambient + l.directional * std::max(0.0, nw.dot(light_dir_))) * shade_norm_);
      }
    }
  }
}

double CameraRenderer::lambert(const Primitive& p,
                               const Eigen::Vector3d& normal_body) const noexcept {
  const Eigen::Vector3d n = p.world_from_body * normal_body;
  const LightingConfig& l = config_.lighting;
  return (l.ambient + l.directional * std::max(0.0, n.dot(light_dir_))) * shade_norm_;
}

[[gnu::flatten]] Eigen::Vector3f CameraRenderer::supersample(int col, int row) noexcept {
  // The primitives whose rectangle holds the pixel, in order: the only ones its rays can hit.
  std::size_t count = 0;
  for (std::uint32_t pi = 0; pi < prims_.size(); ++pi) {
    const Primitive& p = prims_[pi];
    if (col >= p.x0 && col <= p.x1 && row >= p.y0 && row <= p.y1) candidates_[count++] = pi;
  }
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
      for (std::size_t c = 0; c < count; ++c) {
        const Primitive& p = prims_[candidates_[c]];
        if (cast(p, dir, hit) && hit.t < best.t) {
          best = hit;
          nearest_prim = &p;
        }
      }
      if (nearest_prim == nullptr) {
        sum += t_board < kInf
                   ? board_point(centre_.x() + t_board * d.x(), centre_.y() + t_board * d.y())
                   : table_f_;
        continue;
      }
      // lambert() of a flat face is the primitive's face_shade, of a curved one computed.
      const float light = best.face < 6
                              ? nearest_prim->face_shade[static_cast<std::size_t>(best.face)]
                              : static_cast<float>(lambert(*nearest_prim, best.normal));
      if (nearest_prim->kind == Kind::kTarget && best.face == kPrintedFace) {
        double x = 0, y = 0;
        sum += (target_plane(r, x, y) ? target_point(x, y) : white_f_) * light;
      } else {
        sum += nearest_prim->paint * light;
      }
    }
  }
  return sum / static_cast<float>(kSub * kSub);
}

}  // namespace armlab::hil
