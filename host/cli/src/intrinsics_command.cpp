// armlab-host calibrate-intrinsics (OpenCV stays in this file).
#include <algorithm>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "armlab/host/vision/intrinsics.hpp"
#include "registry.hpp"

namespace armlab::host {

namespace {

struct IntrinsicsArgs {
  std::string folder;           // checkerboard images (vision::load_calibration_images)
  std::string pattern = "9x6";  // inner corners, COLSxROWS
  double square = 0.025;        // [m] edge of one square
  std::string output;           // intrinsics YAML to write, or empty
  bool free_k3 = false;         // fit k3 too
  bool json = false;
};

int run_calibrate_intrinsics(const IntrinsicsArgs& a) {
  const vision::PatternSize pattern = vision::parse_pattern(a.pattern);
  const std::vector<vision::CalibrationImage> images = vision::load_calibration_images(a.folder);
  vision::IntrinsicsOptions options;
  options.fix_k3 = !a.free_k3;
  const vision::IntrinsicsCalibration c =
      vision::calibrate_intrinsics(images, pattern, a.square, options);
  if (!a.output.empty()) vision::save_intrinsics(a.output, c);
  const vision::Intrinsics& k = c.intrinsics;
  const auto worst =
      std::max_element(c.views.begin(), c.views.end(),
                       [](const vision::CalibrationView& x, const vision::CalibrationView& y) {
                         return x.rms < y.rms;
                       });  // views is never empty here: calibrate_intrinsics needs min_images >= 3
  if (a.json) {
    nlohmann::json views = nlohmann::json::array();
    for (const vision::CalibrationView& v : c.views)
      views.push_back({{"image", v.name}, {"rms_px", v.rms}});
    std::cout << nlohmann::json{{"width", k.width},
                                {"height", k.height},
                                {"fx", k.fx},
                                {"fy", k.fy},
                                {"cx", k.cx},
                                {"cy", k.cy},
                                {"distortion", k.distortion},
                                {"sigma",
                                 {{"fx", c.sigma.fx},
                                  {"fy", c.sigma.fy},
                                  {"cx", c.sigma.cx},
                                  {"cy", c.sigma.cy},
                                  {"distortion", c.sigma.distortion}}},
                                {"reprojection_rms_px", c.rms},
                                {"pattern", {pattern.cols, pattern.rows}},
                                {"square_m", a.square},
                                {"views", views},
                                {"not_found", c.not_found},
                                {"saved", a.output}}
                     .dump()
              << "\n";
    return 0;
  }
  std::cout << "pattern " << pattern.cols << "x" << pattern.rows << " (" << a.square * 1e3
            << " mm squares) found in " << c.views.size() << " of " << images.size()
            << " images in " << a.folder << "\n"
            << std::fixed << std::setprecision(2) << "fx " << k.fx << " +- " << c.sigma.fx
            << " px, fy " << k.fy << " +- " << c.sigma.fy << " px\n"
            << "cx " << k.cx << " +- " << c.sigma.cx << " px, cy " << k.cy << " +- " << c.sigma.cy
            << " px (" << k.width << "x" << k.height << ")\n"
            << std::setprecision(5) << "distortion k1 " << k.distortion[0] << " k2 "
            << k.distortion[1] << " p1 " << k.distortion[2] << " p2 " << k.distortion[3] << " k3 "
            << k.distortion[4] << (options.fix_k3 ? " (fixed)" : "") << "\n"
            << std::setprecision(3) << "reprojection error " << c.rms << " px RMS; worst view "
            << worst->name << " " << worst->rms << " px\n";
  if (!c.not_found.empty()) {
    std::cout << "pattern not found in " << c.not_found.size() << " images:";
    for (const std::string& n : c.not_found) std::cout << " " << n;
    std::cout << "\n";
  }
  if (!a.output.empty()) std::cout << "saved " << a.output << "\n";
  return 0;
}

}  // namespace

namespace cli {

void register_intrinsics_command(Registry& r) {
  const GlobalOptions& g = r.globals();
  auto a = std::make_shared<IntrinsicsArgs>();
  auto* c = r.add("calibrate-intrinsics",
                  "Camera intrinsics (focal lengths, principal point, distortion) from "
                  "checkerboard images, saved as YAML",
                  [a, &g] {
                    a->json = a->json || g.json;  // before or after the subcommand
                    return run_calibrate_intrinsics(*a);
                  });
  c->add_option("--folder", a->folder,
                "Checkerboard images: every *_colour.png (armlab-hil --render-checkerboards or "
                "--record), else every .png/.jpg, in name order")
      ->required();
  c->add_option("--pattern", a->pattern,
                "Inner corners per row x per column, COLSxROWS (10 x 7 squares: 9x6)")
      ->capture_default_str();
  c->add_option("--square", a->square, "Edge of one square [m]")
      ->check(CLI::Range(1e-4, 1.0))
      ->capture_default_str();
  r.finite(c).value("--square", a->square);
  c->add_option("--out", a->output, "Intrinsics YAML to write");
  c->add_flag("--k3", a->free_k3, "Fit the radial term k3 too (wide-angle lenses; else k3 = 0)");
  c->add_flag("--json", a->json, "Print results as JSON");
}

}  // namespace cli

}  // namespace armlab::host
