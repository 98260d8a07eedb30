#include "armlab/common/workspace.hpp"

#include <cmath>
#include <set>

#include "armlab/common/config_dir.hpp"
#include "armlab/common/error.hpp"
#include "armlab/common/yaml_reader.hpp"

namespace armlab::workspace {

Board parse_board(const std::string& yaml_text, const std::string& source_name) {
  const YamlReader r(source_name);
  const YAML::Node root = parse_yaml(yaml_text, source_name);
  Board b;
  const YAML::Node board = r.child(root, "", "board");
  const auto x = r.interval(board, "board", "x");
  const auto y = r.interval(board, "board", "y");
  b.x_min = x[0], b.x_max = x[1], b.y_min = y[0], b.y_max = y[1];
  b.grid = r.number_in(board, "board", "grid", 0.005, 1.0);
  b.grid_line_width = r.number_in(board, "board", "grid_line_width", 0.0, b.grid / 2);
  b.surface_bgr = r.bgr(board, "board", "surface_bgr");
  b.grid_bgr = r.bgr(board, "board", "grid_bgr");
  const YAML::Node plate = r.child(board, "board", "base_plate");
  const auto px = r.interval(plate, "board.base_plate", "x");
  const auto py = r.interval(plate, "board.base_plate", "y");
  b.base_x_min = px[0], b.base_x_max = px[1], b.base_y_min = py[0], b.base_y_max = py[1];

  const YAML::Node tags = r.child(root, "", "tags");
  b.tag_family = r.string(tags, "tags", "family");
  if (b.tag_family != "tagStandard41h12")
    r.fail("tags.family", "'" + b.tag_family + "' is not supported (tagStandard41h12)");
  b.tag_size = r.number_in(tags, "tags", "size", 0.005, 0.5);
  const YAML::Node list = r.sequence(tags, "tags", "list");
  std::set<int> ids;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string at = "tags.list[" + std::to_string(i) + "]";
    BoardTag t;
    t.id = static_cast<int>(r.integer(list[i], at, "id", 0, 2114));  // the family's 2115 codes
    t.centre = {r.number(list[i], at, "x"), r.number(list[i], at, "y")};
    t.yaw = r.number_or(list[i], at, "yaw", 0.0);
    if (!ids.insert(t.id).second) r.fail(at + ".id", std::to_string(t.id) + " appears twice");
    if (!b.on_board(t.centre.x(), t.centre.y()))
      r.fail(at, "tag " + std::to_string(t.id) + " lies off the board");
    b.tags.push_back(t);
  }
  if (b.tags.size() < 4) r.fail("tags.list", "the board needs at least 4 tags");
  return b;
}

Board load_board(const std::filesystem::path& path) {
  return parse_board(read_config_file(path, "board description"), path.string());
}

std::filesystem::path default_board_path() {
  return config_dir() / "board.yaml";
}

std::string_view to_string(Colour c) noexcept {
  switch (c) {
    case Colour::kRed:
      return "red";
    case Colour::kOrange:
      return "orange";
    case Colour::kYellow:
      return "yellow";
    case Colour::kGreen:
      return "green";
    case Colour::kBlue:
      return "blue";
    case Colour::kViolet:
      return "violet";
  }
  return "?";
}

std::optional<Colour> colour_from_string(std::string_view s) noexcept {
  for (const Colour c : kColours) {
    if (to_string(c) == s) return c;
  }
  return std::nullopt;
}

std::array<Eigen::Vector3d, 4> tag_corners(const Board& board, const BoardTag& tag) {
  const double c = std::cos(tag.yaw), s = std::sin(tag.yaw), h = board.tag_size / 2;
  // Tag image columns run along the tag's +x, rows down the image = the tag's -y.
  const std::array<Eigen::Vector2d, 4> local{Eigen::Vector2d(-h, -h), Eigen::Vector2d(h, -h),
                                             Eigen::Vector2d(h, h), Eigen::Vector2d(-h, h)};
  std::array<Eigen::Vector3d, 4> out;
  for (std::size_t i = 0; i < 4; ++i) {
    out[i] = {tag.centre.x() + c * local[i].x() - s * local[i].y(),
              tag.centre.y() + s * local[i].x() + c * local[i].y(), 0.0};
  }
  return out;
}

std::string_view to_string(Shape s) noexcept {
  switch (s) {
    case Shape::kCube:
      return "cube";
    case Shape::kCylinder:
      return "cylinder";
    case Shape::kSemicircle:
      return "semicircle";
    case Shape::kArch:
      return "arch";
  }
  return "?";
}

std::optional<Shape> shape_from_string(std::string_view s) noexcept {
  for (const Shape v : {Shape::kCube, Shape::kCylinder, Shape::kSemicircle, Shape::kArch}) {
    if (to_string(v) == s) return v;
  }
  return std::nullopt;
}

std::string_view to_string(BlockSize s) noexcept {
  return s == BlockSize::kLarge ? "large" : "small";
}

Eigen::Vector3d half_extents(Shape shape, double size) noexcept {
  switch (shape) {
    case Shape::kCube:
    case Shape::kCylinder:
      return Eigen::Vector3d::Constant(size / 2);
    case Shape::kSemicircle:
    case Shape::kArch:
      return {size / 2, size / 4, size / 2};
  }
  return Eigen::Vector3d::Constant(size / 2);
}

}  // namespace armlab::workspace
