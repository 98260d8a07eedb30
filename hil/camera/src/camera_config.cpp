// camera.yaml: the twin camera's configuration, read and checked field by field.
#include "armlab/hil/camera_config.hpp"

#include <cmath>
#include <sstream>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/config_dir.hpp"
#include "armlab/common/error.hpp"
#include "armlab/common/yaml_reader.hpp"

namespace armlab::hil {

namespace {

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

// camera: image size, intrinsics, distortion, depth range, pose.
void read_camera(const YamlReader& r, const YAML::Node& root, CameraConfig& c) {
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
}

void read_lighting(const YamlReader& r, const YAML::Node& root, LightingConfig& l) {
  const YAML::Node li = r.child(root, "", "lighting");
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
}

void read_noise(const YamlReader& r, const YAML::Node& root, NoiseConfig& n) {
  const YAML::Node no = r.child(root, "", "noise");
  n.enabled = read_bool(r, no, "noise", "enabled");
  n.seed = static_cast<std::uint64_t>(r.integer(no, "noise", "seed", 0, (1LL << 62)));
  n.colour_sigma = r.number_in(no, "noise", "colour_sigma", 0, 50);
  const YAML::Node ds = r.child(no, "noise", "depth_sigma");
  n.depth_sigma_base = r.number_in(ds, "noise.depth_sigma", "base", 0, 0.1);
  n.depth_sigma_per_m = r.number_in(ds, "noise.depth_sigma", "per_m", 0, 0.1);
  n.edge_threshold = r.number_in(no, "noise", "edge_threshold", 0.001, 1);
  n.edge_dropout = r.number_in(no, "noise", "edge_dropout", 0, 1);
  n.random_dropout = r.number_in(no, "noise", "random_dropout", 0, 1);
}

}  // namespace

CameraConfig parse_camera_config(const std::string& yaml_text, const std::string& source_name) {
  const YamlReader r(source_name);
  const YAML::Node root = parse_yaml(yaml_text, source_name);
  CameraConfig c;
  c.source = source_name;
  read_camera(r, root, c);
  const YAML::Node env = r.child(root, "", "environment");
  c.table_bgr = r.bgr(env, "environment", "table_bgr");
  c.base_plate_bgr = r.bgr(env, "environment", "base_plate_bgr");
  c.tag_white_bgr = r.bgr(env, "environment", "tag_white_bgr");
  c.tag_black_bgr = r.bgr(env, "environment", "tag_black_bgr");
  read_lighting(r, root, c.lighting);
  read_noise(r, root, c.noise);
  return c;
}

CameraConfig load_camera_config(const std::filesystem::path& path) {
  return parse_camera_config(read_config_file(path, "camera description"), path.string());
}

std::filesystem::path default_camera_config_path() {
  return config_dir() / "camera.yaml";
}

std::optional<Eigen::Vector2d> project_point(const CameraConfig& camera,
                                             const Eigen::Vector3d& world) {
  const Eigen::Vector3d p = camera.world_from_camera.inverse() * world;
  if (p.z() <= 1e-9) return std::nullopt;
  return camera::to_pixel(camera.intrinsics, p.x() / p.z(), p.y() / p.z());
}

}  // namespace armlab::hil
