#include "colour_command.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "armlab/common/error.hpp"
#include "armlab/common/recording.hpp"
#include "armlab/common/workspace.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "armlab/host/vision/colour_model.hpp"
#include "armlab/host/vision/detection.hpp"
#include "armlab/host/vision/frame_source.hpp"

namespace armlab::host {
namespace {

// The cubes of a recorded frame's truth that the camera sees from above: on the board or on
// a stack, not held, with no block on them.
std::vector<vision::KnownBlock> visible_cubes(const std::filesystem::path& folder,
                                              std::uint64_t index) {
  const std::filesystem::path json_path = recording::frame_files(folder, index).json;
  const recording::FrameRecord record = recording::read_frame_json(json_path, index);
  if (!record.blocks)
    throw ConfigError(json_path.string() +
                      ": no blocks (record the frame with armlab-hil --record)");
  std::vector<int> supports;
  for (const recording::BlockRecord& b : *record.blocks) supports.push_back(b.support);
  std::vector<vision::KnownBlock> out;
  for (const recording::BlockRecord& b : *record.blocks) {
    if (b.shape != workspace::Shape::kCube || b.held || b.off_board || b.level < 0 ||
        std::find(supports.begin(), supports.end(), b.id) != supports.end())
      continue;
    vision::KnownBlock k;
    k.colour = b.colour;
    k.size = b.size;
    k.top_centre = b.top_centre;
    k.yaw = b.yaw;
    out.push_back(k);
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
    const auto cubes = visible_cubes(a.folder, *index);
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
