// The recorded frame's JSON reader (recording.hpp): every field that is present is checked
// for its type and range before it is used, and a refusal names the file, the field's path,
// its value and the rule.
#include <climits>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "armlab/common/error.hpp"
#include "armlab/common/recording.hpp"

namespace armlab::recording {

namespace {

using Json = nlohmann::json;

// A value as a refusal quotes it: its JSON, cut short when long (a fuzzed input can be large).
std::string shown(const Json& v) {
  std::string text = v.dump(-1, ' ', false, Json::error_handler_t::replace);
  constexpr std::size_t kLongest = 60;
  if (text.size() > kLongest) text = text.substr(0, kLongest - 3) + "...";
  return text;
}

std::string num(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", x);
  return text;
}

std::string item(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

// Typed access to one file's fields; every refusal is a ConfigError "<where>: <path>: <why>".
class Fields {
 public:
  explicit Fields(const std::string& where) : where_(where) {}

  [[noreturn]] void fail(const std::string& path, const std::string& why) const {
    throw ConfigError(where_ + ": " + path + ": " + why);
  }

  // The member `name` of the object `parent` (at `path`), or nullptr when it has none.
  [[nodiscard]] static const Json* find(const Json& parent, const char* name) {
    const auto it = parent.find(name);
    return it == parent.end() ? nullptr : &*it;
  }
  [[nodiscard]] const Json& need(const Json& parent, const std::string& path,
                                 const char* name) const {
    const Json* v = find(parent, name);
    if (v == nullptr) fail(join(path, name), "missing (required)");
    return *v;
  }
  [[nodiscard]] static std::string join(const std::string& path, const char* name) {
    return path.empty() ? std::string(name) : path + "." + name;
  }

  void object(const Json& v, const std::string& path) const {
    if (!v.is_object()) fail(path, shown(v) + " is not an object");
  }
  void array(const Json& v, const std::string& path, std::size_t size) const {
    if (!v.is_array() || v.size() != size)
      fail(path, shown(v) + " is not an array of " + std::to_string(size) + " numbers");
  }
  [[nodiscard]] double number(const Json& v, const std::string& path) const {
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      fail(path, shown(v) + " is not a finite number");
    return v.get<double>();
  }
  [[nodiscard]] double number_at_least(const Json& v, const std::string& path, double lo,
                                       const std::string& what) const {
    const double x = number(v, path);
    if (x < lo) fail(path, shown(v) + " is not " + what);
    return x;
  }
  // A number with a fraction, or out of range (1e300 as a width), is refused, never cast.
  [[nodiscard]] std::int64_t whole(const Json& v, const std::string& path, std::int64_t lo,
                                   std::int64_t hi) const {
    const bool fits = v.is_number_unsigned()
                          ? v.get<std::uint64_t>() <= static_cast<std::uint64_t>(hi)
                          : v.is_number_integer();
    if (!fits || v.get<std::int64_t>() < lo || v.get<std::int64_t>() > hi)
      fail(path, shown(v) + " is not a whole number in " + std::to_string(lo) + ".." +
                     std::to_string(hi));
    return v.get<std::int64_t>();
  }
  [[nodiscard]] int integer(const Json& v, const std::string& path, int lo) const {
    return static_cast<int>(whole(v, path, lo, INT_MAX));
  }
  [[nodiscard]] std::uint64_t count(const Json& v, const std::string& path) const {
    if (!v.is_number_unsigned()) fail(path, shown(v) + " is not a count (a whole number >= 0)");
    return v.get<std::uint64_t>();
  }
  [[nodiscard]] bool boolean(const Json& v, const std::string& path) const {
    if (!v.is_boolean()) fail(path, shown(v) + " is not true or false");
    return v.get<bool>();
  }
  [[nodiscard]] std::string text(const Json& v, const std::string& path) const {
    if (!v.is_string()) fail(path, shown(v) + " is not a string");
    return v.get<std::string>();
  }
  template <std::size_t N>
  [[nodiscard]] std::array<double, N> numbers(const Json& v, const std::string& path) const {
    array(v, path, N);
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = number(v[i], item(path, i));
    return out;
  }
  [[nodiscard]] Eigen::Vector3d point(const Json& v, const std::string& path) const {
    const auto p = numbers<3>(v, path);
    return {p[0], p[1], p[2]};
  }
  [[nodiscard]] Eigen::Matrix3d rotation(const Json& v, const std::string& path) const;
  [[nodiscard]] Eigen::Isometry3d transform(const Json& v, const std::string& path) const;
  void check_rotation(const Eigen::Matrix3d& r, const std::string& path) const;

 private:
  const std::string& where_;
};

// A rotation must be one: R^T R = I and det R = +1, to 1e-6 (the recorder writes doubles in
// full, so a recorded one is exact to rounding).
constexpr double kOrthonormal = 1e-6;

void Fields::check_rotation(const Eigen::Matrix3d& r, const std::string& path) const {
  const double off = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > kOrthonormal || r.determinant() < 0)
    fail(path, "is not a rotation (R^T R differs from I by " + num(off) +
                   ", det R = " + num(r.determinant()) + ")");
}

Eigen::Matrix3d Fields::rotation(const Json& v, const std::string& path) const {
  const auto m = numbers<9>(v, path);
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) r(i, k) = m[static_cast<std::size_t>(3 * i + k)];
  }
  check_rotation(r, path);
  return r;
}

Eigen::Isometry3d Fields::transform(const Json& v, const std::string& path) const {
  const auto m = numbers<16>(v, path);
  Eigen::Matrix4d t;
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k < 4; ++k) t(i, k) = m[static_cast<std::size_t>(4 * i + k)];
  }
  if (t.row(3) != Eigen::RowVector4d(0, 0, 0, 1))
    fail(path, "is not a rigid transform (its last row is not 0, 0, 0, 1)");
  check_rotation(t.block<3, 3>(0, 0), path);
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.matrix() = t;
  return out;
}

camera::Intrinsics read_intrinsics(const Fields& f, const Json& k, const std::string& where) {
  const std::string path = "intrinsics";
  f.object(k, path);
  camera::Intrinsics in;
  constexpr std::int64_t kSide = camera::kMaxImageSide;
  in.width = static_cast<int>(f.whole(f.need(k, path, "width"), path + ".width", 1, kSide));
  in.height = static_cast<int>(f.whole(f.need(k, path, "height"), path + ".height", 1, kSide));
  in.fx = f.number(f.need(k, path, "fx"), path + ".fx");
  in.fy = f.number(f.need(k, path, "fy"), path + ".fy");
  in.cx = f.number(f.need(k, path, "cx"), path + ".cx");
  in.cy = f.number(f.need(k, path, "cy"), path + ".cy");
  if (const Json* d = Fields::find(k, "distortion"))
    in.distortion = f.numbers<5>(*d, path + ".distortion");
  camera::validate(in, where + ": " + path);  // focal lengths, the principal point in the image
  return in;
}

BlockRecord read_block(const Fields& f, const Json& b, const std::string& path) {
  f.object(b, path);
  BlockRecord out;
  out.id = f.integer(f.need(b, path, "id"), path + ".id", 0);
  if (const Json* s = Fields::find(b, "shape")) {
    const auto shape = workspace::shape_from_string(f.text(*s, path + ".shape"));
    if (!shape) f.fail(path + ".shape", shown(*s) + " is not a shape (cube, cylinder, ...)");
    out.shape = *shape;
  }
  const Json& c = f.need(b, path, "colour");
  const auto colour = workspace::colour_from_string(f.text(c, path + ".colour"));
  if (!colour)
    f.fail(path + ".colour",
           shown(c) + " is not a block colour (red, orange, yellow, green, blue, violet)");
  out.colour = *colour;
  out.size = f.number(f.need(b, path, "size"), path + ".size");
  if (!(out.size > 0)) f.fail(path + ".size", shown(b.at("size")) + " is not a size > 0 [m]");
  out.centre = f.point(f.need(b, path, "centre"), path + ".centre");
  out.top_centre = f.point(f.need(b, path, "top_centre"), path + ".top_centre");
  out.yaw = f.number(f.need(b, path, "yaw"), path + ".yaw");
  out.rotation = f.rotation(f.need(b, path, "rotation"), path + ".rotation");
  if (const Json* v = Fields::find(b, "level")) out.level = f.integer(*v, path + ".level", -1);
  if (const Json* v = Fields::find(b, "held")) out.held = f.boolean(*v, path + ".held");
  if (const Json* v = Fields::find(b, "off_board"))
    out.off_board = f.boolean(*v, path + ".off_board");
  if (const Json* v = Fields::find(b, "support"))
    out.support = f.integer(*v, path + ".support", -1);
  return out;
}

std::vector<BlockRecord> read_blocks(const Fields& f, const Json& blocks) {
  if (!blocks.is_array()) f.fail("blocks", shown(blocks) + " is not an array of blocks");
  std::vector<BlockRecord> out;
  out.reserve(blocks.size());
  for (std::size_t i = 0; i < blocks.size(); ++i)
    out.push_back(read_block(f, blocks[i], item("blocks", i)));
  return out;
}

EventCounts read_events(const Fields& f, const Json& e) {
  f.object(e, "events");
  EventCounts out;
  const auto counter = [&](const char* name, std::uint64_t& to) {
    if (const Json* v = Fields::find(e, name)) to = f.count(*v, Fields::join("events", name));
  };
  counter("grasps", out.grasps);
  counter("releases", out.releases);
  counter("misses", out.misses);
  counter("knocks", out.knocks);
  counter("topples", out.topples);
  counter("off_board", out.off_board);
  return out;
}

CheckerboardRecord read_checkerboard(const Fields& f, const Json& t) {
  const std::string path = "checkerboard";
  f.object(t, path);
  CheckerboardRecord out;
  out.inner_cols =
      static_cast<int>(f.whole(f.need(t, path, "inner_cols"), path + ".inner_cols", 2, 64));
  out.inner_rows =
      static_cast<int>(f.whole(f.need(t, path, "inner_rows"), path + ".inner_rows", 2, 64));
  out.square =
      f.number_at_least(f.need(t, path, "square_m"), path + ".square_m", 1e-9, "a length > 0 [m]");
  out.margin =
      f.number_at_least(f.need(t, path, "margin_m"), path + ".margin_m", 0, "a length >= 0 [m]");
  out.thickness = f.number_at_least(f.need(t, path, "thickness_m"), path + ".thickness_m", 0,
                                    "a length >= 0 [m]");
  out.world_from_board =
      f.transform(f.need(t, path, "world_from_board"), path + ".world_from_board");
  out.camera_from_board =
      f.transform(f.need(t, path, "camera_from_board"), path + ".camera_from_board");
  const Json& corners = f.need(t, path, "corners_px");
  const auto most = static_cast<std::size_t>(out.inner_cols * out.inner_rows);
  if (!corners.is_array() || corners.size() > most)
    f.fail(path + ".corners_px",
           shown(corners) + " is not an array of at most " + std::to_string(most) + " [u, v]");
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const auto uv = f.numbers<2>(corners[i], item(path + ".corners_px", i));
    out.corners_px.emplace_back(uv[0], uv[1]);
  }
  return out;
}

// index, stamp_s, depth_scale_m and the arm (joints, gripper, finger_offset).
void read_scalars(const Fields& f, const Json& j, FrameRecord& out) {
  if (const Json* v = Fields::find(j, "index")) {
    if (!v->is_number_unsigned()) f.fail("index", shown(*v) + " is not a frame number");
    out.index = v->get<std::uint64_t>();
  }
  if (const Json* v = Fields::find(j, "stamp_s"))
    out.stamp = f.number_at_least(*v, "stamp_s", 0, "a time >= 0 [s]");
  if (const Json* v = Fields::find(j, "depth_scale_m")) {
    if (f.number(*v, "depth_scale_m") != kDepthScale)
      f.fail("depth_scale_m", shown(*v) + " is not 0.001 (the depth PNGs hold millimetres)");
  }
  if (const Json* v = Fields::find(j, "joints")) {
    if (!v->is_array() || v->size() != kin::kArmJoints)
      f.fail("joints",
             "expected " + std::to_string(kin::kArmJoints) + " angles [rad], got " + shown(*v));
    out.joints = f.numbers<kin::kArmJoints>(*v, "joints");
  }
  if (const Json* v = Fields::find(j, "gripper")) out.gripper = f.number(*v, "gripper");
  if (const Json* v = Fields::find(j, "finger_offset"))
    out.finger_offset = f.number_at_least(*v, "finger_offset", 0, "a distance >= 0 [m]");
}

FrameRecord read_record(const Fields& f, const Json& j, const std::string& where,
                        std::uint64_t index) {
  if (!j.is_object()) f.fail("the frame", shown(j) + " is not a JSON object");
  FrameRecord out;
  out.index = index;
  out.intrinsics = read_intrinsics(f, f.need(j, "", "intrinsics"), where);
  read_scalars(f, j, out);
  if (const Json* v = Fields::find(j, "world_from_camera"))
    out.world_from_camera = f.transform(*v, "world_from_camera");
  if (const Json* v = Fields::find(j, "tool")) out.tool = f.transform(*v, "tool");
  if (const Json* v = Fields::find(j, "blocks")) out.blocks = read_blocks(f, *v);
  if (const Json* v = Fields::find(j, "events")) out.events = read_events(f, *v);
  if (const Json* v = Fields::find(j, "checkerboard")) out.checkerboard = read_checkerboard(f, *v);
  return out;
}

}  // namespace

FrameRecord parse_frame_json(std::string_view json_text, const std::string& where,
                             std::uint64_t index) {
  const Fields fields(where);
  try {
    return read_record(fields, Json::parse(json_text), where, index);
  } catch (const Json::exception& e) {  // the text is no JSON (the fields are checked above)
    throw ConfigError(where + ": " + e.what());
  }
}

FrameRecord read_frame_json(const std::filesystem::path& json_path, std::uint64_t index) {
  std::ifstream in(json_path);
  if (!in) throw IoError("recorded frame: cannot read " + json_path.string());
  std::stringstream text;
  text << in.rdbuf();
  return parse_frame_json(text.str(), json_path.string(), index);
}

}  // namespace armlab::recording
