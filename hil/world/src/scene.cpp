#include "armlab/hil/scene.hpp"

#include <cmath>
#include <random>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/error.hpp"
#include "armlab/common/yaml_reader.hpp"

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

// ---------------------------------------------------------------------------------------
// Block geometry

Eigen::Isometry3d upright_pose(double x, double y, double z, double yaw) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = Eigen::Vector3d(x, y, z);
  p.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return p;
}

double yaw_of(const Eigen::Matrix3d& r) {
  return std::atan2(r(1, 0), r(0, 0));
}

// Footprints as rectangles (centre, yaw, half sizes), by the separating axis test.
bool footprints_overlap(const Block& a, const Block& b, double shrink) {
  const Eigen::Vector2d ca = a.pose.translation().head<2>(), cb = b.pose.translation().head<2>();
  const double ya = yaw_of(a.pose.linear()), yb = yaw_of(b.pose.linear());
  const Eigen::Vector2d ha = a.half_extents().head<2>().array() - shrink;
  const Eigen::Vector2d hb = b.half_extents().head<2>().array() - shrink;
  const Eigen::Vector2d axes[4] = {{std::cos(ya), std::sin(ya)},
                                   {-std::sin(ya), std::cos(ya)},
                                   {std::cos(yb), std::sin(yb)},
                                   {-std::sin(yb), std::cos(yb)}};
  const Eigen::Vector2d d = cb - ca;
  for (const Eigen::Vector2d& n : axes) {
    const double ra = ha.x() * std::abs(n.dot(axes[0])) + ha.y() * std::abs(n.dot(axes[1]));
    const double rb = hb.x() * std::abs(n.dot(axes[2])) + hb.y() * std::abs(n.dot(axes[3]));
    if (std::abs(d.dot(n)) > ra + rb) return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------
// Seeded random scenes

namespace {

void check_counts(const SceneSpec& spec) {
  if (spec.blocks < 0 || spec.distractors < 0)
    throw Error("scene: " + std::to_string(spec.blocks) + " blocks and " +
                std::to_string(spec.distractors) + " distractors: neither may be negative");
  if (spec.blocks + spec.distractors > kMaxSceneObjects) {
    throw Error("scene: " + std::to_string(spec.blocks) + " blocks and " +
                std::to_string(spec.distractors) + " distractors are more than the limit of " +
                std::to_string(kMaxSceneObjects) + " objects in a random scene");
  }
}

void check_size(double s) {
  if (!(s >= kMinBlockSize && s <= kMaxBlockSize))
    throw Error("scene: block size " + std::to_string(s) + " m is outside " +
                std::to_string(kMinBlockSize) + ".." + std::to_string(kMaxBlockSize) + " m");
}

void check_objects(const SceneSpec& spec) {
  if (spec.objects.size() > static_cast<std::size_t>(kMaxSceneObjects)) {
    throw Error("scene: " + std::to_string(spec.objects.size()) +
                " objects are more than the limit of " + std::to_string(kMaxSceneObjects) +
                " objects in a random scene");
  }
  for (const SceneObject& o : spec.objects) check_size(o.size);
}

void check_spec(const SceneSpec& spec) {
  if (!spec.objects.empty()) {
    check_objects(spec);
  } else {
    check_counts(spec);
    if (spec.sizes.empty() || spec.colours.empty())
      throw Error("scene: give at least one size and one colour");
    for (const double s : spec.sizes) check_size(s);
  }
  if (spec.max_stack < 1 || spec.max_stack > kMaxSceneStack)
    throw Error("scene: max_stack " + std::to_string(spec.max_stack) + " is outside 1.." +
                std::to_string(kMaxSceneStack));
  if (!(spec.r_min >= 0 && spec.r_min < spec.r_max))
    throw Error("scene: the ring r_min " + std::to_string(spec.r_min) + " .. r_max " +
                std::to_string(spec.r_max) + " m is empty");
  if (!(spec.stack_share >= 0 && spec.stack_share <= 1 && spec.touch_share >= 0 &&
        spec.touch_share <= 1))
    throw Error("scene: stack_share " + std::to_string(spec.stack_share) + " and touch_share " +
                std::to_string(spec.touch_share) + " must be within 0..1");
  if (!(spec.x_min < spec.x_max && spec.y_min < spec.y_max))
    throw Error("scene: the region is empty");
}

// Places the blocks one after another. Every choice draws from the one seeded generator in
// a fixed order, so that a seed makes the same scene on every run.
class SceneGenerator {
 public:
  SceneGenerator(const Board& board, const SceneSpec& spec, std::uint64_t seed)
      : board_(board),
        spec_(spec),
        seed_(seed),
        rng_(seed),
        ux_(spec.x_min, spec.x_max),
        uy_(spec.y_min, spec.y_max) {}

  std::vector<Block> run() {
    const int total = spec_.objects.empty() ? spec_.blocks + spec_.distractors
                                            : static_cast<int>(spec_.objects.size());
    for (int n = 0; n < total; ++n) {
      Block b = spec_.objects.empty() ? draw(n) : listed(n);
      const bool distractor = b.shape != Shape::kCube;
      bool placed = false;
      if (!distractor && spec_.max_stack > 1 && u01_(rng_) < spec_.stack_share)
        placed = place_on_stack(b);
      if (!placed) placed = place_on_board(b);
      if (!placed) {
        throw Error("scene: no room for block " + std::to_string(b.id) + " of " +
                    std::to_string(total) + " in the region (seed " + std::to_string(seed_) + ")");
      }
    }
    return out_;
  }

 private:
  // Block n's shape, colour and size (n from 0; the distractors come after the cubes).
  Block draw(int n) {
    Block b;
    b.id = n + 1;
    const bool distractor = n >= spec_.blocks;
    b.shape = distractor ? std::array<Shape, 3>{Shape::kCylinder, Shape::kSemicircle,
                                                Shape::kArch}[rng_() % 3]
                         : Shape::kCube;
    b.colour = spec_.colours[rng_() % spec_.colours.size()];
    b.size = distractor ? 0.03 + 0.01 * u01_(rng_) : spec_.sizes[rng_() % spec_.sizes.size()];
    return b;
  }

  // Object n of the spec's list.
  [[nodiscard]] Block listed(int n) const {
    const SceneObject& o = spec_.objects[static_cast<std::size_t>(n)];
    Block b;
    b.id = n + 1;
    b.shape = o.shape;
    b.colour = o.colour;
    b.size = o.size;
    return b;
  }

  // On top of an earlier cube of the same size or larger whose stack has room.
  bool place_on_stack(Block& b) {
    const std::vector<std::size_t> bases = stack_bases(b);
    if (bases.empty()) return false;
    const std::size_t k = bases[rng_() % bases.size()];
    const Eigen::Vector3d c = out_[k].pose.translation();
    const double h = b.half_extents().z();
    b.pose = upright_pose(c.x() + jitter_(rng_), c.y() + jitter_(rng_),
                          c.z() + out_[k].half_extents().z() + h,
                          yaw_of(out_[k].pose.linear()) + tilt_(rng_));
    if (!fits(b, static_cast<int>(k))) return false;
    level_.push_back(level_[k] + 1);
    out_.push_back(b);
    return true;
  }

  [[nodiscard]] std::vector<std::size_t> stack_bases(const Block& b) const {
    std::vector<std::size_t> bases;
    for (std::size_t j = 0; j < out_.size(); ++j) {
      bool top = true;
      for (std::size_t k = 0; k < out_.size(); ++k) {
        if (level_[k] == level_[j] + 1 && footprints_overlap(out_[k], out_[j], 1e-4)) top = false;
      }
      if (top && out_[j].shape == Shape::kCube && out_[j].size >= b.size - 1e-9 &&
          level_[j] + 1 < spec_.max_stack)
        bases.push_back(j);
    }
    return bases;
  }

  // Anywhere in the region, or (a share) against a face of an earlier board block.
  bool place_on_board(Block& b) {
    const double h = b.half_extents().z();
    for (int attempt = 0; attempt < 400; ++attempt) {
      if (!out_.empty() && u01_(rng_) < spec_.touch_share) {
        const Block& o = out_[rng_() % out_.size()];
        if (o.pose.translation().z() > o.half_extents().z() + 1e-6) continue;
        const double yaw = yaw_of(o.pose.linear());
        const double side = static_cast<double>(rng_() % 4) * kPi / 2;
        const double dist = o.half_extents().x() + b.half_extents().x() + 3e-4;
        const Eigen::Vector3d c = o.pose.translation();
        b.pose = upright_pose(c.x() + dist * std::cos(yaw + side),
                              c.y() + dist * std::sin(yaw + side), h, yaw);
      } else {
        b.pose = upright_pose(ux_(rng_), uy_(rng_), h, uyaw_(rng_));
      }
      if (fits(b, -1)) {
        level_.push_back(0);
        out_.push_back(b);
        return true;
      }
    }
    return false;
  }

  // With spec.confine: the centre inside the region and the ring.
  [[nodiscard]] bool confined(const Eigen::Vector3d& c) const {
    if (!spec_.confine) return true;
    const double r = std::hypot(c.x(), c.y());
    return c.x() >= spec_.x_min && c.x() <= spec_.x_max && c.y() >= spec_.y_min &&
           c.y() <= spec_.y_max && r >= spec_.r_min && r <= spec_.r_max;
  }

  // On the board with its whole turning circle, clear of the base plate and the tags.
  [[nodiscard]] bool free_of_fixtures(const Block& b) const {
    const Eigen::Vector3d c = b.pose.translation();
    if (!confined(c)) return false;
    const double r = b.half_extents().head<2>().norm();
    if (c.x() - r < board_.x_min || c.x() + r > board_.x_max || c.y() - r < board_.y_min ||
        c.y() + r > board_.y_max)
      return false;
    if (c.x() + r > board_.base_x_min - 0.01 && c.x() - r < board_.base_x_max + 0.01 &&
        c.y() + r > board_.base_y_min - 0.01 && c.y() - r < board_.base_y_max + 0.01)
      return false;
    const double tag_half = board_.tag_size * 9.0 / 10.0 + 0.01;  // the printed tag and a margin
    for (const BoardTag& t : board_.tags) {
      if (std::abs(c.x() - t.centre.x()) < tag_half + r &&
          std::abs(c.y() - t.centre.y()) < tag_half + r)
        return false;
    }
    return true;
  }

  // Clear of every earlier block whose height range it shares (so a stacked block does not
  // overhang into a taller neighbour), except the one it stands on (`base`, -1 for none).
  [[nodiscard]] bool fits(const Block& b, int base) const {
    if (!free_of_fixtures(b)) return false;
    const double bottom = b.pose.translation().z() - b.half_extents().z();
    const double top = b.pose.translation().z() + b.half_extents().z();
    for (std::size_t j = 0; j < out_.size(); ++j) {
      if (static_cast<int>(j) == base) continue;
      const double oz = out_[j].pose.translation().z(), oh = out_[j].half_extents().z();
      if (oz + oh <= bottom + 1e-6 || oz - oh >= top - 1e-6) continue;
      if (footprints_overlap(b, out_[j], 2e-4)) return false;
    }
    return true;
  }

  const Board& board_;
  const SceneSpec& spec_;
  std::uint64_t seed_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> ux_, uy_;
  std::uniform_real_distribution<double> uyaw_{-kPi / 4, kPi / 4}, u01_{0, 1};
  std::uniform_real_distribution<double> jitter_{-0.002, 0.002}, tilt_{-0.15, 0.15};
  std::vector<Block> out_;
  std::vector<int> level_;  // per block: 0 on the board, 1 on one block, ...
};

}  // namespace

std::vector<Block> generate_scene(const Board& board, const SceneSpec& spec, std::uint64_t seed) {
  check_spec(spec);
  return SceneGenerator(board, spec, seed).run();
}

// ---------------------------------------------------------------------------------------
// Scene files

std::vector<Block> parse_scene(const std::string& yaml_text, const std::string& source_name) {
  const YamlReader r(source_name);
  const YAML::Node root = parse_yaml(yaml_text, source_name);
  const YAML::Node list = r.sequence(root, "", "blocks");
  std::vector<Block> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string at = "blocks[" + std::to_string(i) + "]";
    Block b;
    b.id = static_cast<int>(r.integer(list[i], at, "id", 0, 1000000));
    const std::string shape =
        YamlReader::has(list[i], "shape") ? r.string(list[i], at, "shape") : "cube";
    const auto s = shape_from_string(shape);
    if (!s)
      r.fail(at + ".shape", "'" + shape + "' is not a shape (cube, cylinder, semicircle, arch)");
    b.shape = *s;
    const std::string colour = r.string(list[i], at, "colour");
    const auto c = colour_from_string(colour);
    if (!c)
      r.fail(at + ".colour",
             "'" + colour + "' is not a colour (red, orange, yellow, green, blue, violet)");
    b.colour = *c;
    b.size = r.number_in(list[i], at, "size", 0.01, 0.1);
    const double z = r.number_or(list[i], at, "z", 0.0);
    b.pose = upright_pose(r.number(list[i], at, "x"), r.number(list[i], at, "y"),
                          z + b.half_extents().z(), r.number_or(list[i], at, "yaw", 0.0));
    out.push_back(b);
  }
  return out;
}

std::vector<Block> load_scene(const std::string& path) {
  return parse_scene(read_config_file(path, "scene"), path);
}

std::string scene_to_yaml(const std::vector<Block>& blocks) {
  YAML::Emitter e;
  e << YAML::Comment("armlab scene: blocks in the world frame [m, rad]; z = bottom face");
  e << YAML::BeginMap << YAML::Key << "blocks" << YAML::Value << YAML::BeginSeq;
  for (const Block& b : blocks) {
    const Eigen::Vector3d c = b.pose.translation();
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "id" << YAML::Value << b.id << YAML::Key
      << "shape" << YAML::Value << std::string(to_string(b.shape)) << YAML::Key << "colour"
      << YAML::Value << std::string(to_string(b.colour)) << YAML::Key << "size" << YAML::Value
      << b.size << YAML::Key << "x" << YAML::Value << c.x() << YAML::Key << "y" << YAML::Value
      << c.y() << YAML::Key << "z" << YAML::Value << c.z() - b.half_extents().z() << YAML::Key
      << "yaw" << YAML::Value << yaw_of(b.pose.linear()) << YAML::EndMap;
  }
  e << YAML::EndSeq << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace armlab::hil
