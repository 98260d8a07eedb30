// The detector's colour model: the YAML loader and saver (see colour_model.hpp).
#include "armlab/host/vision/colour_model.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

#include "armlab/common/config_dir.hpp"
#include "armlab/common/error.hpp"
#include "armlab/common/yaml_reader.hpp"

namespace armlab::host::vision {

double hue_distance_deg(double a, double b) noexcept {
  const double d = std::fmod(std::abs(a - b), 360.0);
  return std::min(d, 360.0 - d);
}

std::optional<workspace::Colour> ColourModel::colour_of_hue(double hue_deg) const noexcept {
  std::optional<workspace::Colour> best;
  double best_d = 1e9;
  for (std::size_t i = 0; i < colours.size(); ++i) {
    const double d = hue_distance_deg(hue_deg, colours[i].hue);
    if (d <= colours[i].tolerance && d < best_d) {
      best_d = d;
      best = workspace::kColours[i];
    }
  }
  return best;
}

namespace {

std::string names_of_colours() {
  std::string out;
  for (const workspace::Colour c : workspace::kColours)
    out += (out.empty() ? "" : ", ") + std::string(workspace::to_string(c));
  return out;
}

}  // namespace

ColourModel parse_colour_model(const std::string& yaml_text, const std::string& source_name) {
  const YamlReader r(source_name);
  const YAML::Node root = parse_yaml(yaml_text, source_name);
  if (!root.IsMap()) r.fail("(top)", "expected a mapping with colours, min_saturation, min_value");
  ColourModel m;
  m.min_saturation = r.number_in(root, "", "min_saturation", 0, 255);
  m.min_value = r.number_in(root, "", "min_value", 0, 255);
  const YAML::Node colours = r.child(root, "", "colours");
  if (!colours.IsMap())
    r.fail("colours", "expected a mapping of colour names, got " + r.text(colours));
  std::set<workspace::Colour> seen;
  for (const auto& entry : colours) {
    if (!entry.first.IsScalar())
      r.fail("colours", "a colour's name must be a word, got " + r.text(entry.first));
    const std::string name = entry.first.Scalar();
    const std::string at = "colours." + valid_utf8(name);
    const std::optional<workspace::Colour> c = workspace::colour_from_string(name);
    if (!c)
      r.fail(at, "unknown colour " + r.text(entry.first) + " (the colours: " + names_of_colours() +
                     ")");
    seen.insert(*c);
    ColourClass& k = m[*c];
    k.hue = r.number_in(entry.second, at, "hue", 0, 360);
    if (k.hue >= 360)
      r.fail(at + ".hue", r.text(entry.second["hue"]) + " is outside 0..360 (exclusive)");
    k.tolerance = r.number_in(entry.second, at, "tolerance", 0, 180);
    if (k.tolerance <= 0)
      r.fail(at + ".tolerance", r.text(entry.second["tolerance"]) + " must be above 0 deg");
  }
  for (const workspace::Colour c : workspace::kColours)
    if (seen.count(c) == 0)
      r.fail("colours." + std::string(workspace::to_string(c)),
             "missing field (every colour needs "
             "a hue and a tolerance)");
  return m;
}

ColourModel load_colour_model(const std::filesystem::path& path) {
  return parse_colour_model(read_config_file(path, "colour model"), path.string());
}

std::string colour_model_yaml(const ColourModel& model, const std::string& comment) {
  std::ostringstream s;
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) s << "# " << line << "\n";
  s << std::fixed << std::setprecision(1);
  s << "# Hue centre and tolerance [deg] of each block colour in OpenCV's HSV of the frame\n"
       "# white-balanced on the board's mat (armlab/host/vision/colour_model.hpp).\n"
       "colours:\n";
  for (const workspace::Colour c : workspace::kColours) {
    const ColourClass& k = model[c];
    s << "  " << workspace::to_string(c) << ": {hue: " << k.hue << ", tolerance: " << k.tolerance
      << "}\n";
  }
  s << "# Less saturated (board, tags, table) or darker (shadows) pixels are no paint (0..255).\n"
    << "min_saturation: " << model.min_saturation << "\n"
    << "min_value: " << model.min_value << "\n";
  return s.str();
}

void save_colour_model(const std::filesystem::path& path, const ColourModel& model,
                       const std::string& comment) {
  std::ofstream out(path);
  out << colour_model_yaml(model, comment);
  if (!out) throw IoError("colour model: cannot write " + path.string());
}

std::filesystem::path default_colour_model_path() {
  return config_dir() / "vision.yaml";
}

}  // namespace armlab::host::vision
