// The camera noise's Gaussian table (camera_noise.hpp).
#include "camera_noise.hpp"

#include <cmath>

namespace armlab::hil {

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

}  // namespace armlab::hil
