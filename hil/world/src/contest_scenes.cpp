#include "armlab/hil/contest_scenes.hpp"

#include <algorithm>
#include <random>
#include <string>

#include "armlab/common/contest_geometry.hpp"
#include "armlab/common/error.hpp"

namespace armlab::hil {

namespace {

using contest::Contest;

// The objects' kinds are drawn from a stream of their own (the placement draws from the
// seed itself), with the standard library's raw engine only: its output is specified, so a
// seed lists the same objects with any library.
class Draw {
 public:
  explicit Draw(std::uint64_t seed) : rng_(seed ^ 0x5DEECE66DULL) {}
  std::size_t below(std::size_t n) { return static_cast<std::size_t>(rng_() % n); }
  double unit() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }
  template <typename T>
  void shuffle(std::vector<T>& v) {  // Fisher-Yates
    for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[below(i)]);
  }

 private:
  std::mt19937_64 rng_;
};

std::vector<SceneObject> rainbow(double size, Shape shape = Shape::kCube) {
  std::vector<SceneObject> out;
  for (Colour c : kColours) out.push_back({shape, c, size});
  return out;
}

void append(std::vector<SceneObject>& to, const std::vector<SceneObject>& more) {
  to.insert(to.end(), more.begin(), more.end());
}

// The six colours, three of them small cubes and three large, which three drawn.
std::vector<SceneObject> three_and_three(Draw& d) {
  std::vector<SceneObject> out = rainbow(kLargeBlock);
  d.shuffle(out);
  for (std::size_t i = 0; i < 3; ++i) out[i].size = kSmallBlock;
  return out;
}

// n cubes of random sizes and colours.
std::vector<SceneObject> random_cubes(Draw& d, int n) {
  std::vector<SceneObject> out;
  for (int i = 0; i < n; ++i) {
    const double size = d.below(2) == 0 ? kSmallBlock : kLargeBlock;
    out.push_back({Shape::kCube, kColours[d.below(kColours.size())], size});
  }
  return out;
}

// Line 'em up's distractors: one cylinder, one semicircle, one arch and one more of the
// three, random colours, 30..40 mm.
std::vector<SceneObject> distractors(Draw& d) {
  std::vector<Shape> shapes{Shape::kCylinder, Shape::kSemicircle, Shape::kArch};
  shapes.push_back(shapes[d.below(3)]);
  std::vector<SceneObject> out;
  for (Shape s : shapes)
    out.push_back({s, kColours[d.below(kColours.size())], 0.03 + 0.01 * d.unit()});
  return out;
}

// Stack 'em high level 3: six semicircles or arches (which, drawn per colour) ROYGBV.
std::vector<SceneObject> shapes_to_stack(Draw& d) {
  std::vector<SceneObject> out = rainbow(kLargeBlock);
  for (SceneObject& o : out) o.shape = d.below(2) == 0 ? Shape::kSemicircle : Shape::kArch;
  return out;
}

std::vector<SceneObject> sorting_objects(Draw& d, int level, int random_count) {
  if (level == 1)
    return {{Shape::kCube, Colour::kRed, kLargeBlock},
            {Shape::kCube, Colour::kGreen, kLargeBlock},
            {Shape::kCube, Colour::kBlue, kLargeBlock}};
  if (level == 2) return three_and_three(d);
  return random_cubes(d, random_count);
}

std::vector<SceneObject> objects_of(Contest c, int level, Draw& d, int blocks) {
  std::vector<SceneObject> out;
  switch (c) {
    case Contest::kPickNSort:
      return sorting_objects(d, level, 9);
    case Contest::kPickNStack:
      return level == 1   ? rainbow(kLargeBlock)
             : level == 2 ? three_and_three(d)
                          : random_cubes(d, 6);
    case Contest::kLineEmUp:
      out = rainbow(kLargeBlock);
      if (level >= 2) append(out, rainbow(kSmallBlock));
      if (level == 3) append(out, distractors(d));
      return out;
    case Contest::kStackEmHigh:
      if (level == 3) {
        out = rainbow(kSmallBlock);
        append(out, shapes_to_stack(d));
        return out;
      }
      out = rainbow(kLargeBlock);
      if (level == 2) append(out, rainbow(kSmallBlock));
      return out;
    case Contest::kToTheSky:
      for (int i = 0; i < blocks; ++i)
        out.push_back(
            {Shape::kCube, kColours[static_cast<std::size_t>(i) % kColours.size()], kSmallBlock});
      return out;
  }
  return out;
}

// Which levels start pre-stacked, and how high.
int max_stack_of(Contest c, int level) {
  if (level < 2) return 1;
  if (c == Contest::kLineEmUp) return 4;
  if (level == 3 && (c == Contest::kPickNSort || c == Contest::kPickNStack)) return 2;
  return 1;
}

int checked_blocks(Contest c, int level, int blocks) {
  if (c == Contest::kToTheSky) {
    if (blocks == 0) return kSkyDefaultBlocks;
    if (blocks >= 1 && blocks <= kMaxSkyBlocks) return blocks;
    throw Error("contest to-the-sky: " + std::to_string(blocks) + " blocks is outside 1.." +
                std::to_string(kMaxSkyBlocks));
  }
  if (blocks != 0) {
    throw Error("contest " + std::string(contest::to_string(c)) + " level " +
                std::to_string(level) + ": a count of " + std::to_string(blocks) +
                " blocks was given, but its blocks are fixed by the rules (only to-the-sky takes "
                "a count; give 0)");
  }
  return 0;
}

// Line 'em up level 2 and 3 start "in stacks": a scene with none is drawn again.
bool wants_a_stack(Contest c, int level) {
  return c == Contest::kLineEmUp && level >= 2;
}

bool has_a_stack(const std::vector<Block>& blocks) {
  return std::any_of(blocks.begin(), blocks.end(), [](const Block& b) {
    return b.pose.translation().z() - b.half_extents().z() > 1e-4;
  });
}

}  // namespace

SceneSpec contest_spec(const Board& board, Contest c, int level, std::uint64_t seed, int blocks) {
  contest::check_level(c, level);
  const int count = checked_blocks(c, level, blocks);
  Draw d(seed);
  SceneSpec spec;
  spec.objects = objects_of(c, level, d, count);
  d.shuffle(spec.objects);  // ids in no telling order
  const contest::StartRegion& r = contest::kStartRegion;
  spec.confine = true;
  spec.x_min = r.x_min, spec.x_max = r.x_max, spec.y_min = r.y_min, spec.y_max = r.y_max;
  spec.r_min = r.r_min, spec.r_max = r.r_max;
  if (c == Contest::kPickNStack) {
    const contest::ToolBox box = contest::tool_box(board);
    spec.x_min = std::max(spec.x_min, box.x_min + kToolBoxMargin);
    spec.x_max = std::min(spec.x_max, box.x_max - kToolBoxMargin);
    spec.y_max = std::min(spec.y_max, box.y_max - kToolBoxMargin);
  }
  spec.max_stack = max_stack_of(c, level);
  spec.stack_share = c == Contest::kLineEmUp ? 0.5 : 0.3;
  return spec;
}

std::vector<Block> contest_scene(const Board& board, Contest c, int level, std::uint64_t seed,
                                 int blocks) {
  const SceneSpec spec = contest_spec(board, c, level, seed, blocks);
  // A retry draws the placement from a seed derived from the first, the objects unchanged.
  constexpr int kTries = 16;
  std::vector<Block> out;
  for (int k = 0; k < kTries; ++k) {
    out = generate_scene(board, spec, seed + static_cast<std::uint64_t>(k) * 0x9E3779B97F4A7C15ULL);
    if (!wants_a_stack(c, level) || has_a_stack(out)) break;
  }
  return out;
}

}  // namespace armlab::hil
