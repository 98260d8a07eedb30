#include "armlab/host/task/cell.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <thread>

#include "armlab/common/endpoint.hpp"
#include "armlab/common/error.hpp"
#include "armlab/host/clients/host_clock.hpp"
#include "armlab/host/vision/frame_source.hpp"
#include "controller.pb.h"

namespace armlab::host::task {

namespace pb = armlab::controller::v1;

Cell::Cell(ControllerClient& client, const ArmConfig& config, CellOptions options, Say say)
    : client_(client),
      config_(config),
      options_(std::move(options)),
      say_(std::move(say)),
      planner_(std::make_unique<PickPlacePlanner>(config_, options_.motion)),
      kinematics_(config_),
      detector_(std::make_unique<vision::BlockDetector>(
          vision::detector_options(options_.colours, options_.board))),
      tags_(std::make_unique<vision::TagDetector>()) {
  const std::vector<double>& pose = options_.look_pose;
  if (pose.size() < config_.arm_joint_count())
    throw Error("look pose: " + std::to_string(pose.size()) + " angles for " +
                std::to_string(config_.arm_joint_count()) + " arm joints");
  for (std::size_t j = 0; j < look_q_.size(); ++j) look_q_[j] = pose[j];
}

Cell::~Cell() = default;

kin::JointAngles Cell::joints() {
  const pb::JointState s = client_.state();
  kin::JointAngles q{};
  for (std::size_t j = 0; j < q.size(); ++j)
    q[j] = s.joints(static_cast<int>(j)).commanded_position();
  return q;
}

double Cell::opening() {
  const int g = config_.joint_index(config_.gripper.joint);
  const pb::JointState s = client_.next_state(std::chrono::milliseconds(1000));
  const double angle = g >= 0 && g < s.joints_size() ? s.joints(g).position() : 0.0;
  return 2 * (config_.finger_offset(angle) - config_.gripper.pad_thickness);
}

void Cell::run(const PickPlacePlan& plan, const char* what) {
  double last = clock::now();
  execute_plan(client_, config_, plan, [&](const StepReport& r) {
    const double now = clock::now();
    spdlog::debug("{}: {} {} at {:.3f} s ({:.2f} s planned, {:.3f} s taken)", what, r.step->label,
                  r.state, now, r.step->move.duration, now - last);
    last = now;
  });
}

void Cell::set_tallest(double tallest) {
  PickPlaceOptions m = options_.motion;
  m.safe_height = std::clamp(tallest + options_.transit_margin, options_.min_safe_height,
                             options_.max_safe_height);
  if (std::abs(m.safe_height - planner_->options().safe_height) < 0.005) return;
  planner_ = std::make_unique<PickPlacePlanner>(config_, m);
}

void Cell::go_to_look_pose() {
  const kin::JointAngles q = joints();
  double far = 0;
  for (std::size_t j = 0; j < q.size(); ++j) far = std::max(far, std::abs(q[j] - look_q_[j]));
  if (far < 0.01) return;
  run(planner_->go_to(q, look_q_, "to the look pose"), "look");
}

void Cell::drift_check(const vision::FrameData& frame, Sight& out) {
  const auto found =
      vision::detect_expected_tags(*tags_, frame.colour, options_.calibration, options_.board);
  double sum = 0;
  int corners = 0;
  for (const vision::TagDetection& t : found) {
    for (const workspace::BoardTag& bt : options_.board.tags) {
      if (bt.id != t.id) continue;
      const auto world = workspace::tag_corners(options_.board, bt);
      for (std::size_t k = 0; k < world.size(); ++k) {
        const auto px = options_.calibration.world_to_pixel(world[k]);
        if (!px) continue;
        const cv::Point2d d = *px - t.corners[k];
        sum += d.dot(d);
        ++corners;
      }
      ++out.tags;
    }
  }
  out.tag_rms_px = corners > 0 ? std::sqrt(sum / corners) : 0.0;
  last_tags_ = out.tags;
  last_tag_rms_ = out.tag_rms_px;
  last_found_ = found;
}

bool Cell::recalibrate(std::string& why) {
  vision::CalibrationOptions co;
  co.min_tags = 3;  // the arm at its look pose may hide one
  try {
    options_.calibration = vision::calibrate_extrinsics(last_found_, options_.board,
                                                        options_.calibration.intrinsics, co);
  } catch (const Error& e) {
    why = e.what();
    return false;
  }
  return true;
}

Cell::Sight Cell::sight_here() {
  const Endpoint ep = parse_endpoint(options_.camera, "camera", false);
  vision::TwinFrameSource source(ep.host, ep.port);
  std::optional<vision::FrameData> frame = source.next();
  if (!frame) throw IoError("camera " + options_.camera + ": no frame");
  // The arm's measured pose at the exposure (it is standing still) for the mask.
  const pb::JointState s = client_.state();
  vision::ArmMask mask;
  mask.kinematics = &kinematics_;
  for (std::size_t j = 0; j < mask.q.size(); ++j)
    mask.q[j] = s.joints(static_cast<int>(j)).position();
  const int g = config_.joint_index(config_.gripper.joint);
  const double angle = g >= 0 && g < s.joints_size() ? s.joints(g).position() : 0.0;
  mask.finger_offset = config_.finger_offset(angle) - config_.gripper.pad_thickness;
  Sight out;
  out.blocks = detector_->detect(*frame, options_.calibration, mask);
  drift_check(*frame, out);
  out.frame = std::move(*frame);
  return out;
}

std::vector<vision::DetectedBlock> Cell::look_here() {
  return sight_here().blocks;
}

std::vector<vision::DetectedBlock> Cell::look() {
  go_to_look_pose();
  return look_here();
}

Grasp Cell::pick(const PickTarget& target) {
  run(planner_->pick(joints(), target), "pick");
  Grasp g;
  g.expected = target.size;
  g.opening = opening();
  g.held = g.opening >= options_.held_share * target.size;
  return g;
}

void Cell::place(const PlaceTarget& target, double size) {
  run(planner_->place(joints(), target, size), "place");
}

void Cell::wait_until_still(std::chrono::milliseconds patience) {
  const double until = clock::now() + std::chrono::duration<double>(patience).count();
  while (clock::now() < until) {
    if (!client_.next_status(std::chrono::milliseconds(1000)).moving()) return;
  }
  throw Error("the arm is still moving " + std::to_string(patience.count()) + " ms after a stop");
}

std::optional<std::string> Cell::clear_fault(std::chrono::milliseconds patience) {
  const pb::ControllerStatus st = client_.next_status(std::chrono::milliseconds(1000));
  if (st.lifecycle() != pb::ControllerStatus::FAULT) return std::nullopt;
  const double until = clock::now() + std::chrono::duration<double>(patience).count();
  for (;;) {
    try {
      client_.clear_fault();
      // A fault leaves the arm limp where torque went off: on again, holding where it is.
      if (client_.next_status(std::chrono::milliseconds(1000)).lifecycle() ==
          pb::ControllerStatus::TORQUE_OFF)
        client_.set_torque(true);
      return st.fault_reason();
    } catch (const CommandRejected& e) {
      if (clock::now() > until)
        throw Error("the controller stays in FAULT (" + st.fault_reason() + "): " + e.what());
      clock::sleep_for(std::chrono::milliseconds(200));
    }
  }
}

void Cell::open_gripper() {
  client_.gripper_open();
  clock::sleep_for(std::chrono::milliseconds(400));
}

}  // namespace armlab::host::task
