#include "vision_commands.hpp"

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
#include "armlab/host/controller_client.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "armlab/host/vision/colour_model.hpp"
#include "armlab/host/vision/detection.hpp"
#include "armlab/host/vision/frame_source.hpp"
#include "controller.pb.h"

namespace armlab::host {

namespace {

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

}  // namespace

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

int run_detect(const VisionArgs& a) {
  // Everything that can be checked without a frame first.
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
  const workspace::Board board = workspace::load_board(a.board);
  const vision::Calibration cal = vision::load_calibration(a.calibration);
  const ArmConfig config = load_arm_config(a.arm_config);
  const vision::FrameData frame = one_frame(a);
  // Read right after the frame, so that the angles are those of the exposure (arm at rest).
  std::optional<ArmPose> arm;
  if (!a.controller.empty())
    arm = arm_from_controller(a.controller, config);
  else
    arm = arm_from_frame(frame, config);
  if (cal.intrinsics.width != frame.colour.cols || cal.intrinsics.height != frame.colour.rows) {
    std::ostringstream m;
    m << "detect: calibration " << a.calibration << " is for " << cal.intrinsics.width << "x"
      << cal.intrinsics.height << " images, frame " << frame.index << " is " << frame.colour.cols
      << "x" << frame.colour.rows
      << ": calibrate on this camera's frames (armlab-host calibrate --out)";
    throw Error(m.str());
  }

  const kin::ArmKinematics kinematics(config);
  std::optional<vision::ArmMask> mask;
  if (arm) {
    vision::ArmMask m;
    m.kinematics = &kinematics;
    m.q = arm->q;
    // The mask's solids take each pad's inner face, as the twin's renderer draws them.
    m.finger_offset = arm->finger_offset - config.gripper.pad_thickness;
    mask = m;
  }
  const vision::BlockDetector detector(vision::detector_options(
      vision::load_colour_model(a.colours.empty() ? vision::default_colour_model_path()
                                                  : std::filesystem::path(a.colours)),
      board));
  const std::vector<vision::DetectedBlock> blocks = detector.detect(frame, cal, mask);
  const vision::TagDetector tag_detector;
  const std::vector<vision::TagDetection> tags = tag_detector.detect(frame.colour);
  int board_tags = 0;
  const double tag_rms = tag_rms_px(tags, board, cal, board_tags);
  if (!a.annotate.empty()) {
    const cv::Mat shown = vision::annotate(frame.colour, blocks, cal, tags);
    if (!cv::imwrite(a.annotate, shown)) throw IoError("detect: cannot write " + a.annotate);
  }
  // More than a few pixels: the camera (or the board) moved since the calibration.
  constexpr double kMovedPx = 2.0;
  if (board_tags > 0 && tag_rms > kMovedPx)
    std::cerr << "armlab-host: detect: the board's tags are " << std::fixed << std::setprecision(1)
              << tag_rms << " px RMS from where " << a.calibration
              << " puts them: has the camera moved? Calibrate again.\n";
  const std::string source = a.camera.empty() ? "folder " + a.folder : "camera " + a.camera;
  const int distractors = static_cast<int>(
      std::count_if(blocks.begin(), blocks.end(), [](const auto& b) { return b.distractor; }));

  if (a.json) {
    nlohmann::json tag_list = nlohmann::json::array();
    for (const vision::TagDetection& t : tags)
      tag_list.push_back({{"id", t.id},
                          {"centre_px", {t.centre.x, t.centre.y}},
                          {"decision_margin", t.decision_margin}});
    nlohmann::json arm_json = nullptr;
    if (arm) {
      arm_json = {
          {"source", arm->source}, {"joints", arm->q}, {"finger_offset_m", arm->finger_offset}};
      if (arm->gripper) arm_json["gripper"] = *arm->gripper;
    }
    std::cout << nlohmann::json{{"frame", frame.index},
                                {"stamp_s", frame.stamp},
                                {"source", source},
                                {"width", frame.colour.cols},
                                {"height", frame.colour.rows},
                                {"arm_mask", arm_json},
                                {"blocks", nlohmann::json::parse(vision::to_json(blocks))},
                                {"tags", tag_list},
                                {"tag_rms_px", tag_rms},
                                {"annotated", a.annotate}}
                     .dump()
              << "\n";
    return 0;
  }
  const double deg = 180.0 / kPi;
  std::cout << "frame " << frame.index << " from " << source << " (" << frame.colour.cols << "x"
            << frame.colour.rows << "); "
            << (arm ? "arm masked at the angles from the " + arm->source : "no arm mask") << "\n";
  if (!blocks.empty()) {
    std::cout << "  #  colour  size   edge [mm]   x [mm]   y [mm]   z [mm]  yaw [deg]  level  "
                 "confidence\n";
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      const vision::DetectedBlock& b = blocks[i];
      const Eigen::Vector3d& p = b.top_centre;
      std::cout << std::right << std::setw(3) << i << "  " << std::left << std::setw(6)
                << workspace::to_string(b.colour) << "  " << std::setw(5)
                << workspace::to_string(b.size) << std::right << std::fixed << std::setprecision(1)
                << std::setw(11) << b.edge_mm << std::setw(9) << p.x() * 1e3 << std::setw(9)
                << p.y() * 1e3 << std::setw(9) << p.z() * 1e3 << std::setw(11) << b.yaw * deg
                << std::setw(7) << b.level << std::setprecision(2) << std::setw(12) << b.confidence
                << (b.distractor ? "  distractor (not a cube)" : "") << "\n";
    }
  }
  std::cout << blocks.size() - static_cast<std::size_t>(distractors) << " blocks";
  if (distractors > 0) std::cout << " and " << distractors << " distractors";
  std::cout << "; " << board_tags << " board tags seen";
  if (board_tags > 0)
    std::cout << ", " << std::setprecision(2) << tag_rms << " px RMS from the calibration";
  std::cout << "\n";
  if (!a.annotate.empty()) std::cout << "wrote " << a.annotate << "\n";
  return 0;
}

}  // namespace armlab::host
