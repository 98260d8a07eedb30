// The work cell as the task layer drives it: the arm through armlab-controller, the camera
// (armlab-hil's twin stream, or any FrameSource's endpoint) with its calibration and the
// block detector. Three verbs: look (the arm out of the camera's view, one fresh frame, its
// blocks), pick (plan, run, and measure the grasp) and place.
//
// A look takes the arm to the look pose (CellOptions),
// connects to the camera afresh, so that the frame was exposed after the arm stopped, and
// detects with the arm masked at its measured angles. A pick's grasp is judged from the
// gripper after the lift: pads stopped by a block stand about its width apart; pads that
// closed on nothing, or on a block that slipped out, stand much nearer.
//
// Not real-time code: allocates, blocks on the controller and the camera, and throws
// armlab::Error naming the step when a plan cannot be made or a move does not succeed.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/kinematics.hpp"
#include "armlab/common/workspace.hpp"
#include "armlab/host/clients/controller_client.hpp"
#include "armlab/host/motion/pick_place.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "armlab/host/vision/colour_model.hpp"
#include "armlab/host/vision/detection.hpp"
#include "armlab/host/vision/frame_source.hpp"

namespace armlab::host::task {

struct CellOptions {
  std::string camera;  // HOST:PORT of the RGB-D stream
  vision::Calibration calibration;
  workspace::Board board;
  vision::ColourModel colours;
  PickPlaceOptions motion;
  // [rad] arm joints where the arm waits while the camera looks: high over its base, where
  // it hides little of the board from a camera above it and is on the way between the
  // board's halves (the tool 284 mm up over (0, 95) mm).
  std::vector<double> look_pose{0.0, -1.2, 0.35, 1.45, 0.0};
  // The transit height over the tallest block seen, and its least [m].
  // At most max_safe_height: a tall tower beside the base is passed by, not over.
  double transit_margin = 0.06, min_safe_height = 0.07, max_safe_height = 0.22;
  // The pads' opening after a grasp, as a share of the block's edge, below which nothing is
  // held (a 25 mm cube holds them about 25 mm apart; closing on nothing, 22 mm).
  double held_share = 0.94;
};

struct Grasp {
  bool held = false;
  double opening = 0;   // [m] between the pads after the lift
  double expected = 0;  // [m] the block's edge
};

class Cell {
 public:
  using Say = std::function<void(const std::string&)>;
  Cell(ControllerClient& client, const ArmConfig& config, CellOptions options, Say say = {});
  ~Cell();
  Cell(const Cell&) = delete;
  Cell& operator=(const Cell&) = delete;

  // The blocks in a frame taken with the arm at the look pose.
  [[nodiscard]] std::vector<vision::DetectedBlock> look();
  // A frame and its blocks without moving the arm (masked where it stands).
  [[nodiscard]] std::vector<vision::DetectedBlock> look_here();
  // The last sight's drift check.
  [[nodiscard]] int last_tags() const noexcept { return last_tags_; }
  [[nodiscard]] double last_tag_rms_px() const noexcept { return last_tag_rms_; }
  // Solves the camera's extrinsics again from the tags the last sight found (at least three;
  // a camera that was bumped, or a calibration from another day): the new calibration
  // replaces the cell's. False, with the reason in `why`, when too few tags were found.
  bool recalibrate(std::string& why);
  [[nodiscard]] const vision::Calibration& calibration() const noexcept {
    return options_.calibration;
  }
  // The same with the frame it was found in.
  // With the drift check: the board's tags found where the calibration expects them and
  // their corners' RMS distance from there (a camera that moved shows here).
  struct Sight {
    vision::FrameData frame;
    std::vector<vision::DetectedBlock> blocks;
    int tags = 0;
    double tag_rms_px = 0;
  };
  [[nodiscard]] Sight sight_here();
  // Transits at transit_margin over `tallest` [m] (a block's top) from now on.
  void set_tallest(double tallest);
  // Picks the block; the grasp as measured. A pick that cannot be planned throws.
  Grasp pick(const PickTarget& target);
  // Places the held block of edge `size`.
  void place(const PlaceTarget& target, double size);
  // Opens the gripper where it is (after a missed grasp).
  void open_gripper();
  void go_to_look_pose();
  // Waits until the controller has brought the arm to rest (a stop after an aborted move
  // brakes for a while), up to `patience`.
  void wait_until_still(std::chrono::milliseconds patience = std::chrono::milliseconds(3000));
  // When the controller is in FAULT: its reason, after clearing it (ClearFault, retried for
  // up to `patience` while the servos do not answer); nullopt when it is not in FAULT.
  // Throws when the fault does not clear.
  std::optional<std::string> clear_fault(
      std::chrono::milliseconds patience = std::chrono::milliseconds(5000));

  [[nodiscard]] kin::JointAngles joints();
  [[nodiscard]] const PickPlacePlanner& planner() const noexcept { return *planner_; }
  [[nodiscard]] const ArmConfig& config() const noexcept { return config_; }
  [[nodiscard]] const CellOptions& options() const noexcept { return options_; }
  // The pads' opening [m] at the gripper's present angle.
  [[nodiscard]] double opening();

 private:
  void run(const PickPlacePlan& plan, const char* what);
  void drift_check(const vision::FrameData& frame, Sight& out);

  ControllerClient& client_;
  ArmConfig config_;
  CellOptions options_;
  Say say_;
  std::unique_ptr<PickPlacePlanner> planner_;
  kin::ArmKinematics kinematics_;
  std::unique_ptr<vision::BlockDetector> detector_;
  std::unique_ptr<vision::TagDetector> tags_;
  int last_tags_ = 0;
  double last_tag_rms_ = 0;
  std::vector<vision::TagDetection> last_found_;  // the board's tags in the last sight
  kin::JointAngles look_q_{};
};

}  // namespace armlab::host::task
