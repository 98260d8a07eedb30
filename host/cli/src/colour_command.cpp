#include "colour_command.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "armlab/common/error.hpp"
#include "armlab/common/workspace.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "armlab/host/vision/colour_model.hpp"
#include "armlab/host/vision/detection.hpp"
#include "armlab/host/vision/frame_source.hpp"

namespace armlab::host {
namespace {

std::string frame_json_name(std::uint64_t index) {
  std::ostringstream s;
  s << "frame_" << std::setw(6) << std::setfill('0') << index << ".json";
  return s.str();
}

// The cubes of a recorded frame's truth that the camera sees from above: on the board or on
// a stack, not held, with no block on them.
std::vector<vision::KnownBlock> visible_cubes(const std::filesystem::path& json_path) {
  std::ifstream in(json_path);
  if (!in) throw IoError("calibrate-colours: cannot read " + json_path.string());
  std::vector<vision::KnownBlock> out;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    if (!j.contains("blocks"))
      throw ConfigError(json_path.string() +
                        ": no blocks (record the frame with armlab-hil --record)");
    std::vector<int> supports;
    for (const auto& b : j.at("blocks")) supports.push_back(b.value("support", -1));
    for (const auto& b : j.at("blocks")) {
      const int id = b.at("id").get<int>();
      if (b.value("shape", "cube") != "cube" || b.value("held", false) ||
          b.value("off_board", false) || b.value("level", 0) < 0 ||
          std::find(supports.begin(), supports.end(), id) != supports.end())
        continue;
      const std::string name = b.at("colour").get<std::string>();
      const auto colour = workspace::colour_from_string(name);
      if (!colour)
        throw ConfigError(json_path.string() + ": block " + std::to_string(id) +
                          ": unknown colour '" + name + "'");
      const auto& top = b.at("top_centre");
      vision::KnownBlock k;
      k.colour = *colour;
      k.size = b.at("size").get<double>();
      k.top_centre = Eigen::Vector3d(top.at(0).get<double>(), top.at(1).get<double>(),
                                     top.at(2).get<double>());
      k.yaw = b.at("yaw").get<double>();
      out.push_back(k);
    }
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(json_path.string() + ": " + e.what());
  }
  return out;
}

struct Sampled {
  vision::FrameData frame;
  std::vector<vision::ColourSamples> samples;
  std::size_t truth_blocks = 0;
  std::string source;
};

Sampled sample_frame(const ColourArgs& a, const vision::ColourModel& base) {
  if (a.camera.empty() == a.folder.empty())
    throw Error(
        "calibrate-colours: give one frame source: --folder DIR (armlab-hil --record) or "
        "--camera HOST:PORT (with --region)");
  if (!a.camera.empty() && a.regions.empty())
    throw Error("calibrate-colours: --camera " + a.camera +
                " gives no truth: mark the blocks with --region COLOUR:x,y,w,h");
  std::vector<vision::ColourRegion> regions;
  for (const std::string& r : a.regions) regions.push_back(vision::parse_colour_region(r));
  const workspace::Board board = workspace::load_board(a.board);
  Sampled s;
  std::optional<std::uint64_t> index;
  if (!a.folder.empty()) {
    const vision::FolderFrameSource source(a.folder);
    index = a.frame ? *a.frame : source.indices().front();
    s.frame = source.read(*index);
    s.source = "folder " + a.folder + " frame " + std::to_string(*index);
  } else {
    vision::TwinFrameSource source(a.camera);
    auto f = source.next();
    if (!f) throw Error("armlab-hil camera " + a.camera + ": no frame");
    s.frame = *f;
    s.source = "camera " + a.camera;
  }
  const vision::Calibration cal =
      a.calibration.empty()
          ? vision::calibrate_extrinsics(s.frame.colour, board, s.frame.intrinsics)
          : vision::load_calibration(a.calibration);
  const cv::Mat balanced = vision::white_balanced(s.frame.colour, s.frame.depth, cal,
                                                  vision::detector_options(base, board));
  if (index && !a.no_truth) {
    const auto cubes = visible_cubes(std::filesystem::path(a.folder) / frame_json_name(*index));
    s.truth_blocks = cubes.size();
    s.samples = vision::top_face_samples(balanced, s.frame.depth, cal, cubes);
  }
  const auto marked = vision::region_samples(balanced, regions);
  s.samples.insert(s.samples.end(), marked.begin(), marked.end());
  return s;
}

void print_table(const vision::LearntModel& m, const vision::ColourModel& base) {
  std::cout << "colour   pixels  chromatic  hue [deg]  tolerance [deg]  spread [deg]  was [deg]\n";
  for (const vision::LearntColour& l : m.learnt)
    std::cout << std::left << std::setw(7) << workspace::to_string(l.colour) << std::right
              << std::setw(8) << l.samples << std::setw(11) << l.chromatic << std::fixed
              << std::setprecision(1) << std::setw(11) << l.learnt.hue << std::setw(17)
              << l.learnt.tolerance << std::setw(14) << l.deviation << std::setw(11)
              << base[l.colour].hue << "\n";
  for (const workspace::Colour c : m.kept)
    std::cout << std::left << std::setw(7) << workspace::to_string(c)
              << " too few pixels: kept from the base model\n";
}

}  // namespace

CLI::App* add_calibrate_colours(CLI::App& app, ColourArgs& a) {
  a.board = workspace::default_board_path().string();
  a.base = vision::default_colour_model_path().string();
  CLI::App* c = app.add_subcommand(
      "calibrate-colours",
      "Learn the detector's colour model (each colour's hue centre and tolerance) from a frame "
      "whose blocks' colours are known, saved as YAML (config/vision.yaml)");
  c->add_option("--folder", a.folder,
                "Frame from a folder recorded with armlab-hil --record: its truth names the "
                "blocks' colours, sizes and poses");
  c->add_option_function<std::uint64_t>(
      "--frame", [&a](std::uint64_t v) { a.frame = v; },
      "With --folder: the recorded frame's index (default: the first)");
  c->add_option("--camera", a.camera, "Frame from armlab-hil --camera HOST:PORT (with --region)");
  c->add_option("--calibration", a.calibration,
                "Calibration YAML (calibrate --out); default: solved from the frame's tags");
  c->add_option("--board", a.board, "Board description (YAML)")->capture_default_str();
  c->add_option("--base", a.base,
                "Colour model whose thresholds, and colours not in the frame, are kept")
      ->capture_default_str();
  c->add_option("--region", a.regions,
                "COLOUR:x,y,w,h: pixels [px] of the frame that show a block of that colour "
                "(repeatable; e.g. red:600,340,12,12 on a red block's top)");
  c->add_flag("--no-truth", a.no_truth, "Ignore the recorded truth: learn from --region only");
  c->add_option("--out", a.output, "Colour model YAML to write");
  c->add_flag("--json", a.json, "Print the learnt model as JSON");
  return c;
}

int run_calibrate_colours(const ColourArgs& a, bool json) {
  const vision::ColourModel base = vision::load_colour_model(a.base);
  const Sampled s = sample_frame(a, base);
  const vision::LearntModel m = vision::learn_colour_model(s.samples, base);
  if (m.learnt.empty())
    throw Error("calibrate-colours: " + s.source + ": no colour had enough pixels (" +
                std::to_string(s.truth_blocks) + " blocks in view from the truth, " +
                std::to_string(a.regions.size()) + " regions)");
  if (!a.output.empty())
    vision::save_colour_model(a.output, m.model,
                              "Learnt by armlab-host calibrate-colours from " + s.source + ".");
  if (json || a.json) {
    nlohmann::json learnt = nlohmann::json::array();
    for (const vision::LearntColour& l : m.learnt)
      learnt.push_back({{"colour", std::string(workspace::to_string(l.colour))},
                        {"pixels", l.samples},
                        {"chromatic", l.chromatic},
                        {"hue_deg", l.learnt.hue},
                        {"tolerance_deg", l.learnt.tolerance},
                        {"spread_deg", l.deviation}});
    nlohmann::json kept = nlohmann::json::array();
    for (const workspace::Colour c : m.kept) kept.push_back(std::string(workspace::to_string(c)));
    std::cout << nlohmann::json{{"source", s.source},
                                {"learnt", learnt},
                                {"kept", kept},
                                {"saved", a.output}}
                     .dump()
              << "\n";
    return 0;
  }
  std::cout << s.source << ": " << s.truth_blocks << " blocks in view from the truth, "
            << a.regions.size() << " regions\n";
  print_table(m, base);
  if (!a.output.empty()) std::cout << "saved " << a.output << "\n";
  return 0;
}

}  // namespace armlab::host
