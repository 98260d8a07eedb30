// The twin's RGB-D camera as configured (config/camera.yaml): image size and intrinsics (the
// common camera model), mount pose, depth range, the colours around the board, lighting and
// the sensor's noise model. The renderer that draws with it is camera.hpp's CameraRenderer.
//
// Noise model (noise.enabled). Figures after the L515's published specification as recalled
// here, not checked against the datasheet: range 0.25..9 m, depth unit 0.25 mm, temporal
// noise about 2.5 mm (1 sigma) at 1 m, more with distance.
//   - depth: Gaussian, sigma(z) = depth_sigma_base + depth_sigma_per_m * z (2.5 mm at 1 m
//     with the defaults), then quantised to 1 mm;
//   - dropouts (0): with probability edge_dropout where the depth jumps by more than
//     edge_threshold to a 4-neighbour (the L515 invalidates mixed returns at depth edges),
//     random_dropout elsewhere, and outside depth_range;
//   - colour: Gaussian per pixel and channel, colour_sigma DN.
// The noise of frame k is a pure function of (seed, k, pixel): rendering is deterministic.
// Lighting (always applied, noise or not): brightness gain, colour temperature against the
// camera's fixed 5000 K white balance (warm light boosts red, cool boosts blue), a vignette.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "armlab/common/camera_model.hpp"

namespace armlab::hil {

// The camera model (intrinsics, distortion, projection, the pose convention) is common's.
using camera::Intrinsics;
using camera::look_at_pose;

struct LightingConfig {
  double brightness = 1.0;             // gain on every channel, 0.2..3 (tests: 0.6..1.4)
  double colour_temperature = 5000.0;  // [K] of the light, 2500..10000 (tests: 3000..6500);
                                       // the camera's white balance is fixed at 5000 K
  // Share of the light's colour cast that the white balance leaves in the image, 0..1
  // (0: perfect auto white balance, 1: a white balance locked at 5000 K).
  double white_balance_residual = 0.5;
  double ambient = 0.45;                      // ambient share, >= 0
  double directional = 0.55;                  // directional (Lambert) share, >= 0
  Eigen::Vector3d direction{0.3, -0.4, 1.0};  // world, toward the light (normalised on load)
  double vignette = 0.1;                      // relative darkening at the image corners, 0..0.8
};

struct NoiseConfig {
  bool enabled = true;
  std::uint64_t seed = 1;
  double colour_sigma = 2.0;          // [DN] per channel
  double depth_sigma_base = 0.002;    // [m]
  double depth_sigma_per_m = 0.0005;  // [m/m]
  double edge_threshold = 0.01;       // [m] depth step to a 4-neighbour that counts as an edge
  double edge_dropout = 0.5;          // probability of 0 at an edge pixel, 0..1
  double random_dropout = 0.002;      // probability of 0 elsewhere, 0..1
};

struct CameraConfig {
  std::filesystem::path source;  // file it was loaded from
  double fps = 30.0;             // [Hz]
  // Image size, focal lengths, principal point and distortion (camera.yaml's width, height,
  // intrinsics and distortion).
  Intrinsics intrinsics = camera::factory_intrinsics();
  double depth_min = 0.25, depth_max = 9.0;  // [m] z-depth range with data
  // The mount, as read from pose: position, look_at, roll (see camera.yaml).
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  std::array<std::uint8_t, 3> table_bgr{96, 112, 128};       // the table around the board
  std::array<std::uint8_t, 3> base_plate_bgr{38, 38, 40};    // the arm's base plate
  std::array<std::uint8_t, 3> tag_white_bgr{235, 235, 235};  // tag paper
  std::array<std::uint8_t, 3> tag_black_bgr{20, 20, 20};     // tag ink
  LightingConfig lighting;
  NoiseConfig noise;
};

// Throws ConfigError naming the file, the field and the value.
[[nodiscard]] CameraConfig load_camera_config(const std::filesystem::path& path);
[[nodiscard]] CameraConfig parse_camera_config(const std::string& yaml_text,
                                               const std::string& source_name = "<string>");
[[nodiscard]] std::filesystem::path default_camera_config_path();  // config/camera.yaml

// Pixel of a world point seen by `camera` (with distortion), as CameraRenderer::project;
// nullopt when it is not in front of the camera.
[[nodiscard]] std::optional<Eigen::Vector2d> project_point(const CameraConfig& camera,
                                                           const Eigen::Vector3d& world);

}  // namespace armlab::hil
