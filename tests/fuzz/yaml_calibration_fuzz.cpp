// The extrinsic calibration's loader (host/vision/src/calibration.cpp). What it accepts is a
// camera: finite numbers, a rigid world_from_camera, an error of 0 px or more.
#include <cmath>

#include "armlab/host/vision/calibration.hpp"
#include "yaml_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return armlab::fuzz::run_loader(data, size, [](const std::string& text) {
    const armlab::host::vision::Calibration c =
        armlab::host::vision::parse_calibration(text, "fuzz.yaml");
    const Eigen::Matrix4d& m = c.world_from_camera.matrix();
    ARMLAB_FUZZ_CHECK(m.allFinite(), "an accepted world_from_camera is not finite");
    ARMLAB_FUZZ_CHECK(m.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1)),
                      "an accepted world_from_camera's last row is not 0 0 0 1");
    ARMLAB_FUZZ_CHECK(std::isfinite(c.reprojection_rms) && c.reprojection_rms >= 0,
                      "an accepted error of %g px", c.reprojection_rms);
    ARMLAB_FUZZ_CHECK(c.intrinsics.fx > 0 && std::isfinite(c.intrinsics.fx) &&
                          c.intrinsics.fy > 0 && std::isfinite(c.intrinsics.fy),
                      "accepted focal lengths %g %g", c.intrinsics.fx, c.intrinsics.fy);
  });
}
