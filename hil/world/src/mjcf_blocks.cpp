// The board and the blocks of the generated MJCF (mjcf.hpp).
#include <cmath>
#include <iomanip>
#include <sstream>

#include "armlab/hil/physics/mjcf.hpp"

namespace armlab::hil::physics::detail {

namespace {

constexpr double kBoardThickness = 0.02;  // [m] the floor lies this far under the board's top
constexpr int kSemicircleSlices = 4;      // boxes that make up a half disc

std::string num(double v) {
  std::ostringstream s;
  s << std::setprecision(10) << v;
  return s.str();
}

// One box geom of a block, centred at (x, y, z) in the block's body frame, half sizes h.
struct Piece {
  Eigen::Vector3d centre;
  Eigen::Vector3d half;
};

std::vector<Piece> cube_pieces(double size) {
  return {{Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(size / 2)}};
}

// A half disc of radius size/2 lying with its flat face at y = -size/4, curving toward +y,
// size high: slices parallel to the flat face, each as wide as the disc at its middle.
std::vector<Piece> semicircle_pieces(double size) {
  const double r = size / 2, flat_y = -size / 4, slice = r / kSemicircleSlices;
  std::vector<Piece> out;
  for (int k = 0; k < kSemicircleSlices; ++k) {
    const double mid = (k + 0.5) * slice;  // distance of the slice's middle from the flat face
    const double half_width = std::sqrt(r * r - mid * mid);
    out.push_back({{0, flat_y + mid, 0}, {half_width, slice / 2, size / 2}});
  }
  return out;
}

// A size x size/2 x size block with a half-round tunnel of radius size/4 along y, open at
// the bottom: the top above the tunnel, two legs beside it, and a filler in each of the
// tunnel's upper corners (outside the round, inside the rectangle around it).
std::vector<Piece> arch_pieces(double size) {
  const double hy = size / 4, r = size / 4, bottom = -size / 2, tunnel_top = bottom + r;
  const double leg_half_x = (size / 2 - r) / 2, leg_centre_x = r + leg_half_x;
  const double corner = 0.7 * r;  // the filler starts where the round has left the square
  const double filler_half = (r - corner) / 2;
  std::vector<Piece> out;
  out.push_back({{0, 0, (tunnel_top + size / 2) / 2}, {size / 2, hy, (size / 2 - tunnel_top) / 2}});
  for (const double side : {-1.0, 1.0}) {
    out.push_back({{side * leg_centre_x, 0, bottom + r / 2}, {leg_half_x, hy, r / 2}});
    out.push_back({{side * (corner + filler_half), 0, bottom + corner + filler_half},
                   {filler_half, hy, filler_half}});
  }
  return out;
}

void block_geoms(std::ostringstream& x, const Block& b, const DynamicsConfig& dyn) {
  const BlockMaterial& m = dyn.blocks;
  const std::string common = " density=\"" + num(m.density) + "\" friction=\"" + num(m.friction) +
                             " " + num(m.torsional) + " " + num(m.rolling) +
                             "\" contype=\"1\" conaffinity=\"3\"/>\n";
  if (b.shape == Shape::kCylinder) {
    x << "      <geom type=\"cylinder\" size=\"" << num(b.size / 2) << " " << num(b.size / 2)
      << "\"" << common;
    // MuJoCo 2.2 meets a cylinder's flat face on a box with one contact point at a time (it
    // rocks); the square prism inscribed in it, massless, gives its flat faces the several
    // points a box gets. Its edges stay inside the round, so it never touches first sideways.
    const double half = b.size / 2 / std::sqrt(2.0);
    x << "      <geom type=\"box\" size=\"" << num(half) << " " << num(half) << " "
      << num(b.size / 2) << "\" density=\"1e-6\" friction=\"" << num(m.friction) << " "
      << num(m.torsional) << " " << num(m.rolling) << "\" contype=\"1\" conaffinity=\"3\"/>\n";
    return;
  }
  const std::vector<Piece> pieces = b.shape == Shape::kSemicircle ? semicircle_pieces(b.size)
                                    : b.shape == Shape::kArch     ? arch_pieces(b.size)
                                                                  : cube_pieces(b.size);
  for (const Piece& p : pieces) {
    x << "      <geom type=\"box\" pos=\"" << vec_text(p.centre) << "\" size=\"" << vec_text(p.half)
      << "\"" << common;
  }
}

}  // namespace

std::string vec_text(const Eigen::Vector3d& v) {
  return num(v.x()) + " " + num(v.y()) + " " + num(v.z());
}

std::string quat_text(const Eigen::Matrix3d& r) {
  const Eigen::Quaterniond q(r);
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}

std::string board_xml(const workspace::Board& board, const DynamicsConfig& dyn) {
  const Eigen::Vector3d centre{(board.x_min + board.x_max) / 2, (board.y_min + board.y_max) / 2,
                               -kBoardThickness / 2};
  const Eigen::Vector3d half{(board.x_max - board.x_min) / 2, (board.y_max - board.y_min) / 2,
                             kBoardThickness / 2};
  const std::string friction = num(dyn.board_friction) + " 0.005 0.0001";
  std::ostringstream x;
  x << "    <geom name=\"floor\" type=\"plane\" size=\"0 0 1\" pos=\"0 0 " << num(-kBoardThickness)
    << "\" friction=\"" << friction << "\" contype=\"1\" conaffinity=\"3\"/>\n";
  x << "    <geom name=\"board\" type=\"box\" pos=\"" << vec_text(centre) << "\" size=\""
    << vec_text(half) << "\" friction=\"" << friction << "\" contype=\"1\" conaffinity=\"3\"/>\n";
  return x.str();
}

std::string blocks_xml(const std::vector<Block>& blocks, const DynamicsConfig& dyn) {
  std::ostringstream x;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const Block& b = blocks[i];
    x << "    <body name=\"block_" << i << "\" pos=\"" << vec_text(b.pose.translation())
      << "\" quat=\"" << quat_text(b.pose.linear()) << "\">\n      <freejoint name=\"block_" << i
      << "\"/>\n";
    block_geoms(x, b, dyn);
    x << "    </body>\n";
  }
  return x.str();
}

}  // namespace armlab::hil::physics::detail
