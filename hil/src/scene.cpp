#include "armlab/hil/scene.hpp"

namespace armlab::hil {

std::array<std::uint8_t, 3> paint_bgr(Colour c) noexcept {
  // Matte acrylic paints as a colour camera sees them under ~5000 K light.
  switch (c) {
    case Colour::kRed:
      return {40, 30, 190};
    case Colour::kOrange:
      return {30, 110, 235};
    case Colour::kYellow:
      return {40, 210, 230};
    case Colour::kGreen:
      return {70, 150, 40};
    case Colour::kBlue:
      return {180, 90, 20};
    case Colour::kViolet:
      return {140, 50, 110};
  }
  return {128, 128, 128};
}

Eigen::Vector3d Block::half_extents() const noexcept {
  return workspace::half_extents(shape, size);
}

}  // namespace armlab::hil
