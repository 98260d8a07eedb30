// armlab-host's camera subcommands: calibrate, birdseye, detect (OpenCV stays in this file).
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/endpoint.hpp"
#include "armlab/common/error.hpp"
#include "armlab/common/kinematics.hpp"
#include "armlab/common/workspace.hpp"
#include "armlab/host/clients/controller_client.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "armlab/host/vision/colour_model.hpp"
#include "armlab/host/vision/detection.hpp"
#include "armlab/host/vision/frame_source.hpp"
#include "registry.hpp"
#include "controller.pb.h"

namespace armlab::host {

namespace {

struct VisionArgs {
  std::string camera;       // HOST:PORT of armlab-hil --camera, or empty
  std::string folder;       // a folder recorded with --record, or empty
  std::string board;        // board description (YAML)
  std::string calibration;  // calibration YAML to write (calibrate) or read (birdseye, detect)
  std::string output;       // image to write (birdseye)
  double px_per_mm = 1.0;   // birdseye scale
  bool json = false;
  // detect
  std::string annotate;                // annotated image to write, or empty
  std::optional<std::uint64_t> frame;  // frame index in --folder; none: the folder's first
  std::string controller;              // armlab-controller HOST:PORT for the arm mask, or empty
  std::string arm_config;              // arm description (YAML) for the arm mask
  std::string colours;                 // colour model (YAML); empty: config/vision.yaml
};

// One frame: the next of the live stream, or frame --frame (else the first) of the folder.
vision::FrameData one_frame(const VisionArgs& a) {
  if (!a.camera.empty() && !a.folder.empty())
    throw Error("give --camera or --folder, not both (--camera " + a.camera + ", --folder " +
                a.folder + ")");
  if (!a.camera.empty()) {
    if (a.frame)
      throw Error("--frame " + std::to_string(*a.frame) +
                  " picks a recorded frame: use it with --folder (--camera takes the stream's "
                  "next frame)");
    vision::TwinFrameSource source(a.camera);
    auto f = source.next();
    if (!f) throw Error("armlab-hil camera " + a.camera + ": no frame");
    return *f;
  }
  if (a.folder.empty())
    throw Error("give a frame source: --camera HOST:PORT (armlab-hil --camera) or --folder DIR");
  vision::FolderFrameSource source(a.folder);
  if (a.frame) return source.read(*a.frame);
  auto f = source.next();
  if (!f) throw Error("recorded folder " + a.folder + ": no frames");
  return *f;
}

// The arm's pose for the detector's mask and where it came from.
struct ArmPose {
  std::string source;  // "controller HOST:PORT" or "recording"
  kin::JointAngles q{};
  std::optional<double> gripper;  // [rad] the gripper joint, when known
  double finger_offset = 0;       // [m] ArmConfig::finger_offset (to the finger, not its pad)
};

// The present (measured) joint angles from armlab-controller's state stream, as an observer.
ArmPose arm_from_controller(const std::string& endpoint, const ArmConfig& config) {
  const Endpoint ep = parse_endpoint(endpoint, "--controller", false);
  ControllerClient c(ep.host, ep.port, "armlab-host detect", false);
  const controller::v1::JointState s = c.state();
  const auto position = [&](const std::string& name) -> std::optional<double> {
    for (const auto& j : s.joints())
      if (j.name() == name) return j.position();
    return std::nullopt;
  };
  ArmPose arm;
  arm.source = "controller " + endpoint;
  for (std::size_t j = 0; j < arm.q.size(); ++j) {
    const std::string& name = config.joints.at(j).name;
    const std::optional<double> p = position(name);
    if (!p)
      throw ProtocolError("--controller " + endpoint + ": the joint state has no joint '" + name +
                          "' (" + std::to_string(s.joints_size()) + " joints streamed)");
    arm.q[j] = *p;
  }
  arm.gripper = position(config.gripper.joint);
  arm.finger_offset = arm.gripper ? config.finger_offset(*arm.gripper) : config.gripper.finger_max;
  return arm;
}

// The arm as armlab-hil recorded it with the frame, if it did.
std::optional<ArmPose> arm_from_frame(const vision::FrameData& f, const ArmConfig& config) {
  if (!f.joints) return std::nullopt;
  ArmPose arm;
  arm.source = "recording";
  arm.q = *f.joints;
  arm.gripper = f.gripper;
  // What the twin drew; else from the gripper's angle; else open.
  arm.finger_offset = f.finger_offset ? *f.finger_offset
                      : f.gripper     ? config.finger_offset(*f.gripper)
                                      : config.gripper.finger_max;
  return arm;
}

// RMS distance [px] of the board tags' corners found in the frame from where the calibration
// projects them: a camera that moved since it was calibrated shows here.
double tag_rms_px(const std::vector<vision::TagDetection>& tags, const workspace::Board& board,
                  const vision::Calibration& cal, int& used) {
  double sum = 0;
  int corners = 0;
  used = 0;
  for (const vision::TagDetection& t : tags) {
    for (const workspace::BoardTag& bt : board.tags) {
      if (bt.id != t.id) continue;
      const auto world = workspace::tag_corners(board, bt);
      for (std::size_t k = 0; k < world.size(); ++k) {
        const auto px = cal.world_to_pixel(world[k]);
        if (!px) continue;
        const cv::Point2d d = *px - t.corners[k];
        sum += d.dot(d);
        ++corners;
      }
      ++used;
    }
  }
  return corners > 0 ? std::sqrt(sum / corners) : 0.0;
}

int run_calibrate(const VisionArgs& a) {
  const workspace::Board board = workspace::load_board(a.board);
  const vision::FrameData frame = one_frame(a);
  const vision::Calibration cal =
      vision::calibrate_extrinsics(frame.colour, board, frame.intrinsics);
  if (!a.calibration.empty()) vision::save_calibration(a.calibration, cal);
  const Eigen::Vector3d t = cal.world_from_camera.translation();
  const kin::RollPitchYaw rpy = kin::to_rpy(cal.world_from_camera.linear());
  const double deg = 180.0 / kPi;
  if (a.json) {
    std::cout << nlohmann::json{{"position_mm", {t.x() * 1e3, t.y() * 1e3, t.z() * 1e3}},
                                {"rpy_deg", {rpy.roll * deg, rpy.pitch * deg, rpy.yaw * deg}},
                                {"reprojection_rms_px", cal.reprojection_rms},
                                {"tags_used", cal.tags_used},
                                {"frame", frame.index},
                                {"saved", a.calibration}}
                     .dump()
              << "\n";
  } else {
    std::cout << std::fixed << std::setprecision(2) << "camera at (" << t.x() * 1e3 << ", "
              << t.y() * 1e3 << ", " << t.z() * 1e3 << ") mm, roll " << rpy.roll * deg << " pitch "
              << rpy.pitch * deg << " yaw " << rpy.yaw * deg << " deg\n"
              << "reprojection error " << std::setprecision(3) << cal.reprojection_rms
              << " px RMS over the corners of " << cal.tags_used.size() << " tags\n";
    if (!a.calibration.empty()) std::cout << "saved " << a.calibration << "\n";
  }
  return 0;
}

int run_birdseye(const VisionArgs& a) {
  const workspace::Board board = workspace::load_board(a.board);
  if (a.calibration.empty()) throw Error("birdseye: give --calibration FILE (from calibrate)");
  const vision::Calibration cal = vision::load_calibration(a.calibration);
  const vision::FrameData frame = one_frame(a);
  const vision::BirdsEye view = vision::birdseye(cal, board, a.px_per_mm);
  const cv::Mat out = vision::warp_birdseye(frame.colour, view);
  if (!cv::imwrite(a.output, out)) throw IoError("birdseye: cannot write " + a.output);
  if (a.json) {
    std::cout << nlohmann::json{{"birdseye", a.output},
                                {"px_per_mm", a.px_per_mm},
                                {"width", view.size.width},
                                {"height", view.size.height}}
                     .dump()
              << "\n";
  } else {
    std::cout << "wrote " << a.output << ": " << view.size.width << " x " << view.size.height
              << " px at " << a.px_per_mm << " px/mm\n";
  }
  return 0;
}

// Everything detect can check without a frame.
void check_detect_args(const VisionArgs& a) {
  if (!a.camera.empty() && !a.folder.empty())
    throw Error("detect: give --camera or --folder, not both (--camera " + a.camera +
                ", --folder " + a.folder + ")");
  if (a.camera.empty() && a.folder.empty())
    throw Error(
        "detect: give a frame source: --camera HOST:PORT (armlab-hil --camera) or --folder DIR "
        "(armlab-hil --record)");
  if (a.calibration.empty())
    throw Error("detect: give --calibration FILE (from armlab-host calibrate --out)");
  if (!a.folder.empty() && !a.controller.empty())
    throw Error("detect: --controller " + a.controller +
                " reads the arm's present joint angles, which belong to a live frame: with "
                "--folder the angles recorded with the frame are used");
}

void check_frame_size(const vision::Calibration& cal, const vision::FrameData& frame,
                      const VisionArgs& a) {
  if (cal.intrinsics.width == frame.colour.cols && cal.intrinsics.height == frame.colour.rows)
    return;
  std::ostringstream m;
  m << "detect: calibration " << a.calibration << " is for " << cal.intrinsics.width << "x"
    << cal.intrinsics.height << " images, frame " << frame.index << " is " << frame.colour.cols
    << "x" << frame.colour.rows
    << ": calibrate on this camera's frames (armlab-host calibrate --out)";
  throw Error(m.str());
}

// The image of the arm the detector leaves out, at the arm's pose when it is known.
std::optional<vision::ArmMask> arm_mask(const std::optional<ArmPose>& arm,
                                        const kin::ArmKinematics& kinematics,
                                        const ArmConfig& config) {
  if (!arm) return std::nullopt;
  vision::ArmMask m;
  m.kinematics = &kinematics;
  m.q = arm->q;
  // The mask's solids take each pad's inner face, as the twin's renderer draws them.
  m.finger_offset = arm->finger_offset - config.gripper.pad_thickness;
  return m;
}

// What detect found in one frame, and what it says about it.
struct DetectReport {
  vision::FrameData frame;
  std::string source;  // "camera HOST:PORT" or "folder DIR"
  std::optional<ArmPose> arm;
  std::vector<vision::DetectedBlock> blocks;
  std::vector<vision::TagDetection> tags;
  int board_tags = 0;  // tags of the board among them
  double tag_rms = 0;  // [px] their corners from where the calibration projects them
};

void print_detect_json(const DetectReport& d, const VisionArgs& a) {
  nlohmann::json tag_list = nlohmann::json::array();
  for (const vision::TagDetection& t : d.tags)
    tag_list.push_back({{"id", t.id},
                        {"centre_px", {t.centre.x, t.centre.y}},
                        {"decision_margin", t.decision_margin}});
  nlohmann::json arm_json = nullptr;
  if (d.arm) {
    arm_json = {
        {"source", d.arm->source}, {"joints", d.arm->q}, {"finger_offset_m", d.arm->finger_offset}};
    if (d.arm->gripper) arm_json["gripper"] = *d.arm->gripper;
  }
  std::cout << nlohmann::json{{"frame", d.frame.index},
                              {"stamp_s", d.frame.stamp},
                              {"source", d.source},
                              {"width", d.frame.colour.cols},
                              {"height", d.frame.colour.rows},
                              {"arm_mask", arm_json},
                              {"blocks", nlohmann::json::parse(vision::to_json(d.blocks))},
                              {"tags", tag_list},
                              {"tag_rms_px", d.tag_rms},
                              {"annotated", a.annotate}}
                   .dump()
            << "\n";
}

void print_detect_table(const DetectReport& d, const VisionArgs& a) {
  const double deg = 180.0 / kPi;
  std::cout << "frame " << d.frame.index << " from " << d.source << " (" << d.frame.colour.cols
            << "x" << d.frame.colour.rows << "); "
            << (d.arm ? "arm masked at the angles from the " + d.arm->source : "no arm mask")
            << "\n";
  if (!d.blocks.empty()) {
    std::cout << "  #  colour  size   edge [mm]   x [mm]   y [mm]   z [mm]  yaw [deg]  level  "
                 "confidence\n";
    for (std::size_t i = 0; i < d.blocks.size(); ++i) {
      const vision::DetectedBlock& b = d.blocks[i];
      const Eigen::Vector3d& p = b.top_centre;
      std::cout << std::right << std::setw(3) << i << "  " << std::left << std::setw(6)
                << workspace::to_string(b.colour) << "  " << std::setw(5)
                << workspace::to_string(b.size) << std::right << std::fixed << std::setprecision(1)
                << std::setw(11) << b.edge_mm << std::setw(9) << p.x() * 1e3 << std::setw(9)
                << p.y() * 1e3 << std::setw(9) << p.z() * 1e3 << std::setw(11) << b.yaw * deg
                << std::setw(7) << b.level << std::setprecision(2) << std::setw(12) << b.confidence
                << (b.distractor ? "  not a cube: " + std::string(workspace::to_string(b.shape))
                                 : "")
                << "\n";
    }
  }
  const auto distractors = static_cast<std::size_t>(
      std::count_if(d.blocks.begin(), d.blocks.end(), [](const auto& b) { return b.distractor; }));
  std::cout << d.blocks.size() - distractors << " blocks";
  if (distractors > 0) std::cout << " and " << distractors << " distractors";
  std::cout << "; " << d.board_tags << " board tags seen";
  if (d.board_tags > 0)
    std::cout << ", " << std::setprecision(2) << d.tag_rms << " px RMS from the calibration";
  std::cout << "\n";
  if (!a.annotate.empty()) std::cout << "wrote " << a.annotate << "\n";
}

int run_detect(const VisionArgs& a) {
  check_detect_args(a);
  const workspace::Board board = workspace::load_board(a.board);
  const vision::Calibration cal = vision::load_calibration(a.calibration);
  const ArmConfig config = load_arm_config(a.arm_config);
  DetectReport d;
  d.frame = one_frame(a);
  // Read right after the frame, so that the angles are those of the exposure (arm at rest).
  d.arm = !a.controller.empty() ? arm_from_controller(a.controller, config)
                                : arm_from_frame(d.frame, config);
  check_frame_size(cal, d.frame, a);
  d.source = a.camera.empty() ? "folder " + a.folder : "camera " + a.camera;
  spdlog::debug("detect: frame {} from {}; {}", d.frame.index, d.source,
                d.arm ? "arm mask from the " + d.arm->source : std::string("no arm mask"));

  const kin::ArmKinematics kinematics(config);
  const vision::BlockDetector detector(vision::detector_options(
      vision::load_colour_model(a.colours.empty() ? vision::default_colour_model_path()
                                                  : std::filesystem::path(a.colours)),
      board));
  d.blocks = detector.detect(d.frame, cal, arm_mask(d.arm, kinematics, config));
  d.tags = vision::TagDetector().detect(d.frame.colour);
  d.tag_rms = tag_rms_px(d.tags, board, cal, d.board_tags);
  if (!a.annotate.empty()) {
    const cv::Mat shown = vision::annotate(d.frame.colour, d.blocks, cal, d.tags);
    if (!cv::imwrite(a.annotate, shown)) throw IoError("detect: cannot write " + a.annotate);
  }
  // More than a few pixels: the camera (or the board) moved since the calibration.
  constexpr double kMovedPx = 2.0;
  if (d.board_tags > 0 && d.tag_rms > kMovedPx)
    spdlog::warn(
        "detect: the board's tags are {:.1f} px RMS from where {} puts them: has the camera "
        "moved? Calibrate again.",
        d.tag_rms, a.calibration);
  if (a.json)
    print_detect_json(d, a);
  else
    print_detect_table(d, a);
  return 0;
}

}  // namespace

namespace cli {

namespace {

// The options of calibrate, birdseye and detect (one set: one subcommand runs).
struct VisionOptions {
  VisionArgs args;
  bool detect_json = false;  // detect's own --json
  std::uint64_t frame = 0;
  const CLI::Option* frame_option = nullptr;
};

void add_frame_source_options(CLI::App* c, VisionArgs& a) {
  c->add_option("--camera", a.camera, "Frames from armlab-hil --camera HOST:PORT");
  c->add_option("--folder", a.folder, "Frames from a folder recorded with --record");
  c->add_option("--board", a.board, "Board description (YAML)")->capture_default_str();
}

void add_detect_options(CLI::App* detect, VisionOptions& o) {
  detect->add_option("--calibration", o.args.calibration,
                     "Calibration YAML (calibrate --out) of the camera the frame comes from");
  detect->add_option("--annotate", o.args.annotate,
                     "Write the frame with the detections and the tags drawn over it (PNG)");
  o.frame_option = detect->add_option(
      "--frame", o.frame, "With --folder: the recorded frame's index (default: the first)");
  detect->add_option(
      "--controller", o.args.controller,
      "armlab-controller HOST:PORT to read the arm's joint angles and gripper from (as an "
      "observer, right after the frame) for the arm mask: the image of the arm's links and "
      "fingers (their boxes at those angles projected through the calibration, 1 cm margin) "
      "is left out, so that the arm and a block it holds are not reported as blocks; a block "
      "partly under the arm may then go unreported too. Keep the arm still. With --folder the "
      "angles recorded with the frame are used instead; with neither, nothing is masked");
  detect->add_flag("--json", o.detect_json,
                   "Print {frame, blocks: [{x, y, z [m], yaw [rad], size, edge_mm, colour, level, "
                   "confidence, distractor}], tags, arm_mask, ...} as JSON");
  detect->add_option("--colours", o.args.colours,
                     "Colour model YAML (calibrate-colours --out; default config/vision.yaml)");
}

int detect_with(const GlobalOptions& g, VisionOptions& o) {
  VisionArgs& a = o.args;
  a.json = g.json || o.detect_json;  // before or after the subcommand
  if (o.frame_option->count() > 0) a.frame = o.frame;
  // The top-level --controller, when given, also names the arm's controller.
  if (a.controller.empty() && g.controller_given()) a.controller = g.controller;
  a.arm_config = g.config_path;
  return run_detect(a);
}

}  // namespace

void register_vision_commands(Registry& r) {
  const GlobalOptions& g = r.globals();
  auto o = std::make_shared<VisionOptions>();
  o->args.board = workspace::default_board_path().string();
  auto* calibrate =
      r.add("calibrate",
            "Camera extrinsics from the board's AprilTags (PnP on all tag corners), saved as YAML",
            [o, &g] {
              o->args.json = g.json;
              return run_calibrate(o->args);
            });
  auto* birdseye =
      r.add("birdseye", "Write a bird's-eye view of the board (homography from the calibration)",
            [o, &g] {
              o->args.json = g.json;
              return run_birdseye(o->args);
            });
  birdseye->add_option("png", o->args.output, "Image to write")->required();
  birdseye->add_option("--scale", o->args.px_per_mm, "Pixels per millimetre")
      ->check(CLI::Range(0.05, 20.0))
      ->capture_default_str();
  r.finite(birdseye).value("--scale", o->args.px_per_mm);
  auto* detect = r.add(
      "detect",
      "Detect the blocks in one frame: colour, size class, top-face centre, yaw and stack level "
      "in the world frame (a table in mm and degrees; --json: metres and radians)",
      [o, &g] { return detect_with(g, *o); });
  for (auto* c : {calibrate, birdseye, detect}) add_frame_source_options(c, o->args);
  calibrate->add_option("--out", o->args.calibration, "Calibration YAML to write");
  birdseye->add_option("--calibration", o->args.calibration, "Calibration YAML (calibrate)")
      ->required();
  add_detect_options(detect, *o);
}

}  // namespace cli

}  // namespace armlab::host
