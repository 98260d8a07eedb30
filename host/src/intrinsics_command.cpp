#include "intrinsics_command.hpp"

#include <algorithm>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "armlab/host/vision/intrinsics.hpp"

namespace armlab::host {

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

}  // namespace armlab::host
